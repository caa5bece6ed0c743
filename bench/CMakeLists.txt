find_package(benchmark REQUIRED)
add_executable(sonodem_bench bench_main.cpp bench_single_bubble.cpp bench_dem.cpp)
target_include_directories(sonodem_bench PRIVATE ${CMAKE_SOURCE_DIR}/tests)
target_link_libraries(sonodem_bench PRIVATE sonodem_solver benchmark::benchmark)

add_subdirectory(study)
