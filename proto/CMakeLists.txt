# protoc + grpc_cpp_plugin for the C++ library; Python stubs for the example
# client are generated too (tests/python uses them).
find_program(GRPC_CPP_PLUGIN grpc_cpp_plugin REQUIRED)
find_program(GRPC_PYTHON_PLUGIN grpc_python_plugin)

set(SONODEM_PROTOS
  ${CMAKE_CURRENT_SOURCE_DIR}/sonodem/v1/scene.proto
  ${CMAKE_CURRENT_SOURCE_DIR}/sonodem/v1/job_service.proto)
set(GRPC_PROTO_DIR /usr/share/grpc-proto)
set(HEALTH_PROTO ${GRPC_PROTO_DIR}/grpc/health/v1/health.proto)

set(GEN_DIR ${CMAKE_CURRENT_BINARY_DIR}/gen)
file(MAKE_DIRECTORY ${GEN_DIR})
# The messages (.pb.cc) and the gRPC stubs (.grpc.pb.cc) by separate
# commands, so each output belongs to one library: sonodem_proto_messages
# (protobuf only: what the scene codec and the fuzz target need) and
# sonodem_proto (the stubs, gRPC).
set(GEN_SOURCES)
set(MESSAGE_SOURCES)
foreach(proto ${SONODEM_PROTOS})
  get_filename_component(stem ${proto} NAME_WE)
  set(out ${GEN_DIR}/sonodem/v1/${stem})
  list(APPEND MESSAGE_SOURCES ${out}.pb.cc)
  list(APPEND GEN_SOURCES ${out}.grpc.pb.cc)
  add_custom_command(
    OUTPUT ${out}.pb.cc ${out}.pb.h
    COMMAND protobuf::protoc --proto_path=${CMAKE_CURRENT_SOURCE_DIR} --cpp_out=${GEN_DIR} ${proto}
    DEPENDS ${proto} ${SONODEM_PROTOS}
    COMMENT "protoc ${stem}.proto")
  add_custom_command(
    OUTPUT ${out}.grpc.pb.cc ${out}.grpc.pb.h
    COMMAND protobuf::protoc
      --proto_path=${CMAKE_CURRENT_SOURCE_DIR}
      --grpc_out=${GEN_DIR} --plugin=protoc-gen-grpc=${GRPC_CPP_PLUGIN}
      ${proto}
    DEPENDS ${proto} ${SONODEM_PROTOS}
    COMMENT "protoc ${stem}.proto (gRPC stubs)")
endforeach()
add_library(sonodem_proto_messages STATIC ${MESSAGE_SOURCES})
target_include_directories(sonodem_proto_messages PUBLIC ${GEN_DIR})
target_link_libraries(sonodem_proto_messages PUBLIC protobuf::libprotobuf)

# grpc.reflection.v1alpha client stubs, for the test that lists services
# through the server's reflection.
set(REFLECTION_PROTO ${GRPC_PROTO_DIR}/grpc/reflection/v1alpha/reflection.proto)
set(reflection_out ${GEN_DIR}/grpc/reflection/v1alpha/reflection)
add_custom_command(
  OUTPUT ${reflection_out}.pb.cc ${reflection_out}.pb.h ${reflection_out}.grpc.pb.cc ${reflection_out}.grpc.pb.h
  COMMAND protobuf::protoc --proto_path=${GRPC_PROTO_DIR}
    --cpp_out=${GEN_DIR} --grpc_out=${GEN_DIR}
    --plugin=protoc-gen-grpc=${GRPC_CPP_PLUGIN} ${REFLECTION_PROTO}
  DEPENDS ${REFLECTION_PROTO}
  COMMENT "protoc reflection.proto")

# grpc.health.v1 client stubs (the server uses gRPC's built-in health
# service; clients and tests need the messages).
set(health_out ${GEN_DIR}/grpc/health/v1/health)
list(APPEND GEN_SOURCES ${health_out}.pb.cc ${health_out}.grpc.pb.cc)
add_custom_command(
  OUTPUT ${health_out}.pb.cc ${health_out}.pb.h ${health_out}.grpc.pb.cc ${health_out}.grpc.pb.h
  COMMAND protobuf::protoc --proto_path=${GRPC_PROTO_DIR}
    --cpp_out=${GEN_DIR} --grpc_out=${GEN_DIR}
    --plugin=protoc-gen-grpc=${GRPC_CPP_PLUGIN} ${HEALTH_PROTO}
  DEPENDS ${HEALTH_PROTO}
  COMMENT "protoc health.proto")

# The server's private protocol with its job processes: messages only.
set(RUNNER_PROTO ${CMAKE_CURRENT_SOURCE_DIR}/sonodem/internal/job_runner.proto)
set(runner_out ${GEN_DIR}/sonodem/internal/job_runner)
list(APPEND GEN_SOURCES ${runner_out}.pb.cc)
add_custom_command(
  OUTPUT ${runner_out}.pb.cc ${runner_out}.pb.h
  COMMAND protobuf::protoc --proto_path=${CMAKE_CURRENT_SOURCE_DIR} --cpp_out=${GEN_DIR} ${RUNNER_PROTO}
  DEPENDS ${RUNNER_PROTO} ${SONODEM_PROTOS}
  COMMENT "protoc job_runner.proto")

add_library(sonodem_proto STATIC ${GEN_SOURCES})
target_include_directories(sonodem_proto PUBLIC ${GEN_DIR})
target_link_libraries(sonodem_proto PUBLIC sonodem_proto_messages gRPC::grpc++)

# Kept apart: the server links gRPC's reflection library, which carries
# its own copy of these messages; linking both would register them twice.
add_library(sonodem_reflection_client STATIC ${reflection_out}.pb.cc ${reflection_out}.grpc.pb.cc)
target_include_directories(sonodem_reflection_client PUBLIC ${GEN_DIR})
target_link_libraries(sonodem_reflection_client PUBLIC protobuf::libprotobuf gRPC::grpc++)

if(GRPC_PYTHON_PLUGIN)
  set(PY_GEN_DIR ${CMAKE_BINARY_DIR}/python)
  file(MAKE_DIRECTORY ${PY_GEN_DIR})
  add_custom_command(
    OUTPUT ${PY_GEN_DIR}/sonodem/v1/job_service_pb2_grpc.py ${PY_GEN_DIR}/sonodem/v1/scene_pb2.py
    COMMAND protobuf::protoc --proto_path=${CMAKE_CURRENT_SOURCE_DIR}
      --python_out=${PY_GEN_DIR} --grpc_python_out=${PY_GEN_DIR}
      --plugin=protoc-gen-grpc_python=${GRPC_PYTHON_PLUGIN}
      ${SONODEM_PROTOS}
    DEPENDS ${SONODEM_PROTOS}
    COMMENT "protoc python stubs")
  add_custom_target(sonodem_python_stubs ALL
    DEPENDS ${PY_GEN_DIR}/sonodem/v1/job_service_pb2_grpc.py)
endif()
