add_library(rehabopt_solvers
  solver.cpp
  finite_difference.cpp
  point_cache.cpp
  sampling.cpp
  multistart.cpp
  pareto.cpp
  nlopt_solver.cpp
  registry.cpp)
add_library(rehabopt::solvers ALIAS rehabopt_solvers)
target_link_libraries(rehabopt_solvers
  PUBLIC rehabopt::evaluators
  PRIVATE NLopt::nlopt Boost::headers TBB::tbb $<BUILD_INTERFACE:rehabopt_warnings>)
if(REHABOPT_WITH_IPOPT)
  target_sources(rehabopt_solvers PRIVATE ipopt_solver.cpp)
  target_link_libraries(rehabopt_solvers PRIVATE PkgConfig::Ipopt)
  target_compile_definitions(rehabopt_solvers PRIVATE REHABOPT_HAVE_IPOPT=1)
endif()
if(REHABOPT_WITH_CERES)
  target_sources(rehabopt_solvers PRIVATE ceres_solver.cpp)
  target_link_libraries(rehabopt_solvers PRIVATE Ceres::ceres)
  target_compile_definitions(rehabopt_solvers PRIVATE REHABOPT_HAVE_CERES=1)
endif()
if(REHABOPT_WITH_PAGMO)
  target_sources(rehabopt_solvers PRIVATE pagmo_solver.cpp)
  target_link_libraries(rehabopt_solvers PRIVATE Pagmo::pagmo)
  target_compile_definitions(rehabopt_solvers PRIVATE REHABOPT_HAVE_PAGMO=1)
endif()
