# Physics library. Depends on nothing but the standard library and fmt, so
# it can be tested and benchmarked alone.
file(GLOB_RECURSE SONODEM_SOLVER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(sonodem_solver STATIC ${SONODEM_SOLVER_SOURCES})
target_include_directories(sonodem_solver PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(sonodem_solver PUBLIC fmt::fmt Eigen3::Eigen Threads::Threads)
target_compile_options(sonodem_solver PRIVATE -Wall -Wextra)
# glibc's vector math library (libmvec, in libc6-dev): the bubble field's
# gas-law powers eight lanes at a time (core/simd_math.hpp). Without it
# (another C library) each lane calls std::pow: slower, the same physics.
find_library(SONODEM_LIBMVEC NAMES mvec)
if(SONODEM_LIBMVEC)
  target_compile_definitions(sonodem_solver PUBLIC SONODEM_HAVE_LIBMVEC)
  target_link_libraries(sonodem_solver PUBLIC ${SONODEM_LIBMVEC})
endif()
