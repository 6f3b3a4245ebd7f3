add_library(rehabopt_problems
  common/units.cpp
  common/dh.cpp
  common/quintic.cpp
  common/mobility.cpp
  registry.cpp
  exoskeleton/gh_joint.cpp
  exoskeleton/arm.cpp
  exoskeleton/arm_follower.cpp
  exoskeleton/arm_targets.cpp
  exoskeleton/body_clearance.cpp
  exoskeleton/shoulder_chain.cpp
  cable_robot/planar_cable_robot.cpp
  cable_robot/spatial_cable_robot.cpp
  cable_robot/spatial_gait.cpp
  cable_robot/tension.cpp
  cable_robot/tension_distribution.cpp
  cable_robot/tension_lp.cpp
  cable_robot/tension_qp.cpp
  cable_robot/capacity_hyperplanes.cpp
  cable_robot/paper_test_region.cpp
  cable_robot/four_cable_lanes.cpp
  cable_robot/interference.cpp
  cable_robot/spatial_interference.cpp
  cable_robot/gait.cpp)
add_library(rehabopt::problems ALIAS rehabopt_problems)
target_include_directories(rehabopt_problems PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
                                                  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/rehabopt>)
target_link_libraries(rehabopt_problems PUBLIC Eigen3::Eigen PRIVATE GLPK::GLPK $<BUILD_INTERFACE:rehabopt_warnings>)
if(REHABOPT_WITH_CERES)
  target_link_libraries(rehabopt_problems PRIVATE Ceres::ceres)
  target_compile_definitions(rehabopt_problems PRIVATE REHABOPT_HAVE_CERES=1)
endif()
# std::sqrt without errno: the only difference is that a negative argument does not set
# errno; it lets the lane loops of the 4-cable and the spatial kernels vectorise.
set_source_files_properties(cable_robot/spatial_cable_robot.cpp PROPERTIES COMPILE_OPTIONS -fno-math-errno)
# And for the 4-cable kernel, GCC's partial-redundancy elimination off: with per-cable
# tension limits it turns the tension test's selects into branches, and the loop over the
# wrenches' points stays scalar (1.6x slower, GCC 12; bench/compare.sh). It moves no
# arithmetic, so the verdicts are the same bits.
set_source_files_properties(cable_robot/four_cable_lanes.cpp PROPERTIES COMPILE_OPTIONS
                            "-fno-math-errno;$<$<CXX_COMPILER_ID:GNU>:-fno-tree-pre>")
