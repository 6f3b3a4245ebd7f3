add_library(rehabopt_solvers
  solver.cpp
  finite_difference.cpp
  point_cache.cpp
  sampling.cpp
  multistart.cpp
  nlopt_solver.cpp
  ipopt_solver.cpp
  registry.cpp)
add_library(rehabopt::solvers ALIAS rehabopt_solvers)
target_link_libraries(rehabopt_solvers
  PUBLIC rehabopt::evaluators
  PRIVATE NLopt::nlopt PkgConfig::Ipopt Boost::headers TBB::tbb rehabopt_warnings)
