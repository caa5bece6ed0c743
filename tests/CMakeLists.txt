find_package(GTest REQUIRED)
include(GoogleTest)

# Physics against analytic results and independent references, and the
# solver's core (thread pool): everything that needs only the solver.
file(GLOB PHYSICS_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/physics/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/core/*.cpp)
if(PHYSICS_TEST_SOURCES)
  add_executable(sonodem_physics_tests ${PHYSICS_TEST_SOURCES})
  target_include_directories(sonodem_physics_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(sonodem_physics_tests PRIVATE sonodem_solver GTest::gtest_main)
  gtest_discover_tests(sonodem_physics_tests DISCOVERY_TIMEOUT 60)
endif()

# Stored outputs of small scenes (tests/regression/regenerate.sh rewrites
# them): a change that moves a number shows up here.
add_executable(sonodem_regression_tests
  regression/test_regression.cpp regression/regression_cases.cpp regression/regression_record.cpp)
target_include_directories(sonodem_regression_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(sonodem_regression_tests PRIVATE sonodem_solver GTest::gtest_main)
target_compile_definitions(sonodem_regression_tests PRIVATE
  SONODEM_REGRESSION_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/regression/data")
gtest_discover_tests(sonodem_regression_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)

# The solver's layering on its #include lines (tests/layering/check_layering.py
# says which folder may include which).
add_test(NAME Layering.SolverIncludesOnlyWhatLiesBelow
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/layering/check_layering.py ${CMAKE_SOURCE_DIR}/solver)

# The accuracy study's tables file (solver/plan/study_tables.generated.hpp)
# is what the study's writer writes, and rows become tables by its rules.
# The writer needs only the solver, so this runs solver-only too.
if(TARGET sonodem_study_tables)
  add_executable(sonodem_study_tables_tests study/test_study_tables.cpp)
  target_link_libraries(sonodem_study_tables_tests PRIVATE sonodem_study_tables GTest::gtest_main)
  target_compile_definitions(sonodem_study_tables_tests PRIVATE
    SONODEM_STUDY_TABLES_FILE="${CMAKE_SOURCE_DIR}/solver/plan/study_tables.generated.hpp")
  gtest_discover_tests(sonodem_study_tables_tests DISCOVERY_TIMEOUT 60)
endif()

if(SONODEM_SOLVER_ONLY)
  return()  # everything below needs the service side (protobuf, HDF5, SQLite, gRPC)
endif()

# Units of the service side: scene codec, validation, store, result files,
# the job manager's subscriptions.
file(GLOB UNIT_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/*.cpp)
# The scene fuzzers' shared properties (fuzz/scene_admission_check.cpp) are
# compiled in: the libFuzzer target (fuzz/fuzz_scene.cpp) checks the same.
add_executable(sonodem_unit_tests ${UNIT_TEST_SOURCES} fuzz/scene_admission_check.cpp)
target_include_directories(sonodem_unit_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(sonodem_unit_tests PRIVATE sonodem_io sonodem_store sonodem_service GTest::gtest_main)
# The scene fuzzer's seeds (test_scene_fuzz.cpp).
target_compile_definitions(sonodem_unit_tests PRIVATE SONODEM_FUZZ_CORPUS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/fuzz/corpus")
gtest_discover_tests(sonodem_unit_tests DISCOVERY_TIMEOUT 60)

# The service through a real server process on loopback with real clients;
# and the gRPC adapter alone, in this process over a fake job backend
# (test_service_adapter.cpp, which links sonodem_service).
file(GLOB SERVICE_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/service/*.cpp)
if(SERVICE_TEST_SOURCES)
  add_executable(sonodem_service_tests ${SERVICE_TEST_SOURCES})
  target_include_directories(sonodem_service_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(sonodem_service_tests PRIVATE sonodem_service sonodem_reflection_client GTest::gtest_main)
  target_compile_definitions(sonodem_service_tests PRIVATE
    SONODEM_SERVER_BIN="$<TARGET_FILE:sonodem-server>"
    SONODEM_CLI_BIN="$<TARGET_FILE:sonodem>"
    SONODEM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_dependencies(sonodem_service_tests sonodem-server sonodem)
  gtest_discover_tests(sonodem_service_tests DISCOVERY_TIMEOUT 60
    PROPERTIES TIMEOUT 300)
endif()

# The Python example client against a real server.
if(TARGET sonodem_python_stubs)
  add_test(NAME PythonExample.SubmitSingleBubblePrintsRmax
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/python/run_python_example.sh
      $<TARGET_FILE:sonodem-server> $<TARGET_FILE:sonodem>
      ${CMAKE_BINARY_DIR}/python ${CMAKE_CURRENT_SOURCE_DIR}/python/submit_single_bubble.py)
  set_tests_properties(PythonExample.SubmitSingleBubblePrintsRmax PROPERTIES TIMEOUT 120)
endif()

# The accuracy study's quick mode, as CI runs it: every knob, the CSVs, the
# plots, and the convergence it measures (tests/study/check_study_accuracy.py
# says what is checked and the bands). sonodem-study is built with the
# benchmarks (bench/study), not in the solver-only configuration.
if(TARGET sonodem-study)
  add_test(NAME Study.AccuracyQuick
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/study/check_study_accuracy.py $<TARGET_FILE:sonodem-study>)
  set_tests_properties(Study.AccuracyQuick PROPERTIES TIMEOUT 300)
endif()
