add_library(rehabopt_evaluators
  evaluator.cpp
  registry.cpp
  exoskeleton/gh_evaluators.cpp)
add_library(rehabopt::evaluators ALIAS rehabopt_evaluators)
target_link_libraries(rehabopt_evaluators PUBLIC rehabopt::problems PRIVATE rehabopt_warnings)
