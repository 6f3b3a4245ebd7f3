#pragma once
// Analyses of spatial cable robots (problem "cable_robot.spatial").
#include "evaluators/analysis.hpp"

namespace rehabopt::cable_robot {

// `cable_robot.spatial_workspace`: Monte-Carlo positions over a box (by default the
// anchors' bounding box) at which every wrench of the load box is feasible, at one constant
// orientation and at every orientation of a grid over an orientation box (the
// total-orientation workspace); their volumes with standard errors, and the positions
// inside each as tables (plotted as three projections).
AnalysisSpec SpatialWorkspaceAnalysisSpec();
// `cable_robot.spatial_layout`: the robot at chosen poses as a drawing table (analysis.hpp's
// columns with z), what interferes flagged by spatial_interference's model.
AnalysisSpec SpatialLayoutAnalysisSpec();
// `cable_robot.spatial_gait`: cable lengths, speeds and minimum-norm tensions along the
// gait-scale pelvis motion (spatial_gait.hpp), for the platform's weight and inertia and a
// support force; peaks and the smallest tension margin.
AnalysisSpec SpatialGaitAnalysisSpec();

}  // namespace rehabopt::cable_robot
