cmake_minimum_required(VERSION 3.25)
# C is enabled because CMake's FindHDF5 probes the C wrapper with a C test file.
project(sonodem VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(SONODEM_BUILD_TESTS "Build the test suites" ON)
# The project is built where it runs (the install script and CI build from
# source on the machine itself), so the solver may use that CPU's vector
# units: the wave update's stencil loops vectorise much better with AVX.
option(SONODEM_NATIVE "Optimise for the building machine's CPU (-march=native)" ON)
include(CheckCXXCompilerFlag)
if(SONODEM_NATIVE)
  check_cxx_compiler_flag(-march=native SONODEM_HAS_MARCH_NATIVE)
  if(SONODEM_HAS_MARCH_NATIVE)
    # No fused multiply-add contraction: results stay the IEEE results of
    # the source's own expressions (exact zeros stay zero, and a number does
    # not change with the CPU's FMA support); the vector units still work.
    add_compile_options(-march=native -ffp-contract=off)
  endif()
endif()
# No errno from the math library: nothing in the project reads errno after a
# math call, and while sqrt may set it GCC must treat every sqrt as a call
# that writes memory, which keeps the DEM's batched contact loop
# (solver/dem/contact/bonded_jkr_batch.hpp) from being vectorised. Results
# do not change: sqrt stays the correctly rounded instruction.
add_compile_options(-fno-math-errno)
option(SONODEM_BUILD_BENCH "Build the benchmarks" ON)
# The layering proof: the solver library, its physics and regression tests
# and its benchmarks build and run with none of gRPC, Protobuf, HDF5, SQLite
# or CLI11 (.ci/run builds this way too, with those packages hidden).
option(SONODEM_SOLVER_ONLY "Build only the solver library with its physics and regression tests" OFF)
# The libFuzzer target for scene parsing and admission (tests/fuzz,
# deploy/run-fuzz.sh builds it in build-fuzz/). clang only: libFuzzer is
# clang's. Debian's protobuf is built with gcc against libstdc++, which
# clang on Debian uses too, so the two link.
option(SONODEM_FUZZ "Build the libFuzzer target tests/fuzz/fuzz_scene.cpp (clang; sanitizers)" OFF)
if(SONODEM_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "SONODEM_FUZZ needs clang (CC=clang CXX=clang++); the C++ compiler is ${CMAKE_CXX_COMPILER_ID}")
  endif()
  if(SONODEM_SOLVER_ONLY)
    message(FATAL_ERROR "SONODEM_FUZZ needs the scene codec (protobuf): not with SONODEM_SOLVER_ONLY")
  endif()
  # Undefined behaviour stops the run (otherwise UBSan prints and goes on,
  # and libFuzzer would not keep the input).
  set(SONODEM_FUZZ_SANITIZERS -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g)
  # Anything else built in this tree links the sanitizers' runtime, as the
  # instrumented libraries need it.
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Threads REQUIRED)
find_package(fmt REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
if(NOT SONODEM_SOLVER_ONLY)
  # Found here, not in the subdirectories, so every target sees the imported
  # targets (find_package results are scoped to the directory that calls it).
  find_package(Protobuf REQUIRED)
  find_package(gRPC CONFIG REQUIRED)
  find_package(HDF5 REQUIRED COMPONENTS C HL)
  find_package(SQLite3 REQUIRED)
  find_package(CLI11 CONFIG REQUIRED)
endif()

# The solver library: physics only (no gRPC, SQLite or HDF5).
add_subdirectory(solver)
if(NOT SONODEM_SOLVER_ONLY)
  # Generated protobuf/gRPC code, scene codec, HDF5 results: shared by the
  # server and the CLI.
  add_subdirectory(proto)
  add_subdirectory(server)
  add_subdirectory(client_cli)
endif()

if(SONODEM_FUZZ)
  # The code under test carries libFuzzer's coverage (fuzzer-no-link) and
  # the sanitizers, so coverage guides the fuzzer through parsing and
  # validation; the target itself links libFuzzer (tests/fuzz).
  foreach(lib sonodem_solver sonodem_proto_messages sonodem_scene_codec)
    target_compile_options(${lib} PRIVATE ${SONODEM_FUZZ_SANITIZERS} -fsanitize=fuzzer-no-link)
  endforeach()
  add_subdirectory(tests/fuzz)
endif()

if(SONODEM_BUILD_BENCH)
  add_subdirectory(bench)
endif()

if(SONODEM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
