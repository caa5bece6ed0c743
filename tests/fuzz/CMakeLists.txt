# The libFuzzer target (only with -DSONODEM_FUZZ=ON; the top-level
# CMakeLists.txt instruments the libraries under test). It links only what
# parsing and admission need: the solver, the scene codec and the protobuf
# messages (no HDF5, SQLite or gRPC).
add_executable(sonodem_fuzz_scene fuzz_scene.cpp scene_admission_check.cpp)
target_include_directories(sonodem_fuzz_scene PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(sonodem_fuzz_scene PRIVATE sonodem_scene_codec)
target_compile_options(sonodem_fuzz_scene PRIVATE ${SONODEM_FUZZ_SANITIZERS} -fsanitize=fuzzer)
target_link_options(sonodem_fuzz_scene PRIVATE ${SONODEM_FUZZ_SANITIZERS} -fsanitize=fuzzer)
