#pragma once
// Analyses of the whole exoskeleton (problem "exoskeleton.arm").
#include <cstdint>

#include "evaluators/analysis.hpp"
#include "problems/exoskeleton/arm.hpp"

namespace rehabopt::exoskeleton {

// The Monte-Carlo core of `exoskeleton.workspace`: handle positions for `samples` joint
// vectors uniform in Table 3's mechanism ranges (sample i is the same for any thread count).
std::vector<Eigen::Vector3d> SampleHandleWorkspace(const ArmDimensions& dims, long long samples, std::uint64_t seed);

// The same samples reduced on the fly: the handle's bounding box, for throughput (no storage).
struct HandleBox {
  Eigen::Vector3d lo, hi;
};
HandleBox HandleWorkspaceBox(const ArmDimensions& dims, long long samples, std::uint64_t seed);

// `exoskeleton.workspace` (section 3.2, Fig. 9): Monte-Carlo samples of the joints,
// uniform in Table 3's mechanism ranges; the handle's point cloud, and its farthest
// positive and negative reach along x, y, z from the base and from the GH centre.
AnalysisSpec ArmWorkspaceAnalysisSpec();
// `exoskeleton.trajectory` (section 3.3, Fig. 10): quintic joint trajectories from start
// to end D-H angles, with joint angles, speeds, accelerations and the handle's path.
AnalysisSpec ArmTrajectoryAnalysisSpec();
// `exoskeleton.shoulder_chain` (section 2.1): the human-machine shoulder chain solved over
// a grid of human poses, its checks, and the passive sliders' strokes.
AnalysisSpec ShoulderChainAnalysisSpec();
// `exoskeleton.shoulder_workspace` (Fig. 6): the shoulder with orthogonal against offset GH axes.
AnalysisSpec ShoulderWorkspaceAnalysisSpec();
// `exoskeleton.mobility` (section 1.2): the passive DOF of each closed chain, Eq. 2.
AnalysisSpec MobilityAnalysisSpec();

// exoskeleton.follow_targets: each target posture or path of the compatibility settings
// followed by the design, and what stops it first (evaluators/exoskeleton/follow_targets.cpp).
AnalysisSpec FollowTargetsAnalysisSpec();
AnalysisSpec CompatibilityGainAnalysisSpec();

}  // namespace rehabopt::exoskeleton
