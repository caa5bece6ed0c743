# sonodem-study: the accuracy study (README "What accuracy costs").
#
# The writer of the solver's tables (solver/plan/study_tables.generated.hpp)
# needs only the solver and fmt, so it is built in every configuration:
# the test that the checked-in file is what it writes runs in the
# solver-only one too.
add_library(sonodem_study_tables STATIC study_tables_writer.cpp)
target_include_directories(sonodem_study_tables PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(sonodem_study_tables PUBLIC sonodem_solver)
target_compile_options(sonodem_study_tables PRIVATE -Wall -Wextra)

# The program runs the solver library in its own process; its command line
# needs CLI11, which the solver-only configuration does without, so it is
# not built there.
if(NOT SONODEM_SOLVER_ONLY)
  add_executable(sonodem-study main.cpp study_command.cpp study_knobs.cpp coupled_outcome_knobs.cpp)
  # The scene codec for the `paper` example itself (protobuf messages only:
  # still no gRPC, SQLite or HDF5 here).
  target_link_libraries(sonodem-study PRIVATE sonodem_study_tables sonodem_scene_codec CLI11::CLI11)
  target_compile_options(sonodem-study PRIVATE -Wall -Wextra)
endif()
