add_library(rehabopt_problems
  common/units.cpp
  registry.cpp
  exoskeleton/gh_joint.cpp)
add_library(rehabopt::problems ALIAS rehabopt_problems)
target_include_directories(rehabopt_problems PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(rehabopt_problems PUBLIC Eigen3::Eigen PRIVATE rehabopt_warnings)
