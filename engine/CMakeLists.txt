add_library(rehabopt_engine
  study.cpp
  study_problem.cpp
  files.cpp
  record.cpp
  batch.cpp
  report.cpp
  svg_plot.cpp
  progress.cpp
  pareto.cpp
  run.cpp
  summary.cpp)
add_library(rehabopt::engine ALIAS rehabopt_engine)
target_link_libraries(rehabopt_engine
  PUBLIC rehabopt::solvers tomlplusplus::tomlplusplus nlohmann_json::nlohmann_json SQLite::SQLite3
  PRIVATE TBB::tbb rehabopt_warnings)
target_compile_definitions(rehabopt_engine PRIVATE REHABOPT_VERSION="${PROJECT_VERSION}")
