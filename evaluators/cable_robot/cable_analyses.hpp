#pragma once
// Analyses of the planar cable robot that reproduce paper 001's figures.
#include "evaluators/analysis.hpp"

namespace rehabopt::cable_robot {

// `cable_robot.gait` (Fig. 6): cable lengths, speeds and accelerations along Eq. 12, and
// the minimum-norm tensions for the pelvis's inertial wrench; peaks per cable.
AnalysisSpec GaitAnalysisSpec();
// `cable_robot.workspace` (Fig. 5): Monte-Carlo samples of constant-orientation slices
// and of the total-orientation workspace; areas with standard errors for the paper's test,
// wrench closure and wrench feasibility, and where the paper's test and closure disagree.
AnalysisSpec WorkspaceAnalysisSpec();
// `cable_robot.orientation_range` (Fig. 4): on a grid over the frame, the largest and the
// smallest orientation reachable from theta = 0 without leaving the workspace.
AnalysisSpec OrientationRangeAnalysisSpec();

}  // namespace rehabopt::cable_robot
