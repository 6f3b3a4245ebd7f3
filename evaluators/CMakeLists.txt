add_library(rehabopt_evaluators
  evaluator.cpp
  interrupt.cpp
  registry.cpp
  exoskeleton/gh_evaluators.cpp
  exoskeleton/arm_analyses.cpp
  exoskeleton/arm_evaluators.cpp
  exoskeleton/compatibility.cpp
  exoskeleton/compatibility_gain.cpp
  exoskeleton/connected_postures.cpp
  exoskeleton/following.cpp
  exoskeleton/follow_targets.cpp
  cable_robot/cable_evaluators.cpp
  cable_robot/spatial_analyses.cpp
  cable_robot/spatial_evaluators.cpp
  cable_robot/cable_analyses.cpp
  cable_robot/interference_shared.cpp
  cable_robot/trajectory.cpp
  cable_robot/workspace_tests.cpp
  analysis.cpp
  boundary_contour.cpp)
add_library(rehabopt::evaluators ALIAS rehabopt_evaluators)
target_link_libraries(rehabopt_evaluators PUBLIC rehabopt::problems TBB::tbb PRIVATE $<BUILD_INTERFACE:rehabopt_warnings>)
