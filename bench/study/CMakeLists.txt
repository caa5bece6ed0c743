# sonodem-study: the accuracy study (README "What accuracy costs"). It runs
# the solver library in its own process; its command line needs CLI11,
# which the solver-only configuration does without, so it is not built
# there.
if(NOT SONODEM_SOLVER_ONLY)
  add_executable(sonodem-study main.cpp study_command.cpp study_knobs.cpp)
  target_include_directories(sonodem-study PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(sonodem-study PRIVATE sonodem_solver CLI11::CLI11)
  target_compile_options(sonodem-study PRIVATE -Wall -Wextra)
endif()
