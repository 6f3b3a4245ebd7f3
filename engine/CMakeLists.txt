add_library(rehabopt_engine
  study.cpp
  study_reader.cpp
  study_builder.cpp
  study_objectives.cpp
  study_solvers.cpp
  study_settings.cpp
  study_sweep.cpp
  study_requirements.cpp
  csv_table.cpp
  study_spec.cpp
  study_spec_reader.cpp
  derived_parameters.cpp
  study_problem.cpp
  files.cpp
  record.cpp
  record_table.cpp
  batch.cpp
  batch_slots.cpp
  evaluation_ranks.cpp
  start_ranks.cpp
  rank_messages.cpp
  mpi_ranks.cpp
  report.cpp
  report_parts.cpp
  report_plots.cpp
  svg_plot.cpp
  progress.cpp
  pareto.cpp
  run.cpp
  run_solvers.cpp
  run_analyses.cpp
  run_summary.cpp
  summary.cpp)
add_library(rehabopt::engine ALIAS rehabopt_engine)
target_link_libraries(rehabopt_engine
  PUBLIC rehabopt::solvers nlohmann_json::nlohmann_json SQLite::SQLite3
  PRIVATE TBB::tbb muparser::muparser tomlplusplus::tomlplusplus $<BUILD_INTERFACE:rehabopt_warnings>)
if(REHABOPT_WITH_MPI)
  target_link_libraries(rehabopt_engine PRIVATE MPI::MPI_CXX)
  set_source_files_properties(mpi_ranks.cpp PROPERTIES COMPILE_DEFINITIONS REHABOPT_HAVE_MPI=1)
endif()
configure_file(version.hpp.in ${PROJECT_BINARY_DIR}/generated/engine/version.hpp @ONLY)
target_include_directories(rehabopt_engine PUBLIC $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/generated>)
