
# Scene codec (proto <-> solver scene, JSON) and HDF5 result files: shared
# by the server and the CLI's embedded run.
# The scene codec, the estimate's message and the example scenes apart
# (protobuf messages only, no HDF5 or gRPC): what scene parsing and
# admission need, so the fuzz target (tests/fuzz) builds and instruments
# only that, and the accuracy study (bench/study) runs the `paper` example
# itself rather than a copy of it.
set(SONODEM_SCENE_CODEC_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/io/scene_codec.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/io/cost_estimate_codec.cpp ${CMAKE_CURRENT_SOURCE_DIR}/io/example_scenes.cpp)
add_library(sonodem_scene_codec STATIC ${SONODEM_SCENE_CODEC_SOURCES})
target_include_directories(sonodem_scene_codec PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(sonodem_scene_codec PUBLIC sonodem_solver sonodem_proto_messages fmt::fmt)
target_compile_options(sonodem_scene_codec PRIVATE -Wall -Wextra)

file(GLOB SONODEM_IO_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/io/*.cpp)
list(REMOVE_ITEM SONODEM_IO_SOURCES ${SONODEM_SCENE_CODEC_SOURCES})
add_library(sonodem_io STATIC ${SONODEM_IO_SOURCES})
target_include_directories(sonodem_io PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${HDF5_INCLUDE_DIRS})
target_link_libraries(sonodem_io PUBLIC sonodem_scene_codec sonodem_proto ${HDF5_C_LIBRARIES} ${HDF5_HL_LIBRARIES} fmt::fmt)
target_compile_options(sonodem_io PRIVATE -Wall -Wextra)

file(GLOB SONODEM_STORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/store/*.cpp)
add_library(sonodem_store STATIC ${SONODEM_STORE_SOURCES})
target_include_directories(sonodem_store PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(sonodem_store PUBLIC SQLite::SQLite3 fmt::fmt)
target_compile_options(sonodem_store PRIVATE -Wall -Wextra)

# The service: a thin gRPC layer over the job manager.
file(GLOB SONODEM_SERVICE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/service/*.cpp)
add_library(sonodem_service STATIC ${SONODEM_SERVICE_SOURCES})
target_include_directories(sonodem_service PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
# libcrypto for the tokens' SHA-256: the system OpenSSL that Debian's gRPC
# links itself (no second SSL library in the process).
find_package(OpenSSL REQUIRED)
target_link_libraries(sonodem_service PUBLIC sonodem_io sonodem_store gRPC::grpc++ PRIVATE OpenSSL::Crypto)
target_compile_options(sonodem_service PRIVATE -Wall -Wextra)

# Reflection only in the executable: gRPC's reflection library carries its
# own copy of the reflection messages, so a test linking the service next
# to the reflection client stubs would register them twice.
add_executable(sonodem-server main.cpp)
target_link_libraries(sonodem-server PRIVATE sonodem_service gRPC::grpc++_reflection)
