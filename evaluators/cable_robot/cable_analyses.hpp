#pragma once
// Analyses of the planar cable robot: paper 001's figures, and the robot drawn.
#include "evaluators/analysis.hpp"

namespace rehabopt::cable_robot {

// `cable_robot.gait` (Fig. 6): cable lengths, speeds and accelerations along Eq. 12, and
// the minimum-norm tensions for the pelvis's inertial wrench; peaks per cable.
AnalysisSpec GaitAnalysisSpec();
// `cable_robot.workspace` (Fig. 5): Monte-Carlo samples of constant-orientation slices
// and of the total-orientation workspace; areas with standard errors for wrench closure,
// wrench feasibility, interference-free and feasible-and-free, and (for the paper's robot,
// or when asked) the paper's test and where it and closure disagree.
AnalysisSpec WorkspaceAnalysisSpec();
// `cable_robot.orientation_range` (Fig. 4): on a grid over the frame, the largest and the
// smallest orientation reachable from theta = 0 without leaving the workspace.
AnalysisSpec OrientationRangeAnalysisSpec();
// `cable_robot.layout`: the frame, cables, platform body and obstacles at chosen poses as
// segments (table "layout"), each flagged when it takes part in an interference.
AnalysisSpec LayoutAnalysisSpec();

}  // namespace rehabopt::cable_robot
