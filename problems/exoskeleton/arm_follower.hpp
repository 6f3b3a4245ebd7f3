#pragma once
// Following a human arm with the exoskeleton's chain (issue 13): the GH joint's three
// revolute joints (Table 2 rows 3-5, axes concurrent, 1 and 2 at any angle) set for a
// humerus orientation in closed form, and numerically with Ceres as a check.
#include <Eigen/Core>
#include <array>
#include <string>

#include "problems/exoskeleton/arm.hpp"

namespace rehabopt::exoskeleton {

// Where the GH joints put the upper arm: in frame 1 (= frame 2', the parallelogram does not
// turn it), the humerus axis z4 (from the elbow up the arm) and the elbow axis z5.
struct GhFrames {
  Eigen::Vector3d axis1, axis2, humerus, elbow_axis;  // z2, z3, z4, z5
};
GhFrames GhFramesAt(const GhRows& rows, const std::array<double, 3>& theta);  // theta3, theta4, theta5

// The GH joints' D-H angles for a humerus axis and an elbow axis (unit, orthogonal, frame
// 1). Axis 3 is the humerus, so axis 2 must be orthogonal to it and at the twist t of row 3
// from axis 1: z3 = a z2 + b h + c (z2 x h) with c = +-sqrt(sin^2 t - k^2) / (1 - k^2),
// k = z2 . h. Two solutions where |k| < sin t, one (a singularity) where |k| = sin t, none
// closer to axis 1: the humerus cannot point within 90 deg - t of +-axis 1. det[z2 z3 z4]
// = -c (1 - k^2), so the two solutions are the two signs of the GH determinant: a motion
// stays on one branch unless it passes the singularity, and `branch` (+1 or -1) names it.
struct GhSolution {
  bool ok = false;                   // false: the humerus is out of the joint's reach
  std::array<double, 3> theta{};     // theta3, theta4, theta5 (rad, in (-pi, pi])
  double determinant = 0.0;          // det[z2 z3 z4] = z2 . (z3 x z4), the GH joint's |det J| with sign
  double reach_margin = 0.0;         // sin t - |k|: 0 at the singularity, < 0 out of reach
};
GhSolution FollowHumerus(const GhRows& rows, const Eigen::Vector3d& humerus, const Eigen::Vector3d& elbow_axis,
                         int branch);

// The same three angles by least squares on the chain's frames (Ceres, from `start`): an
// independent check of the closed form. ok when the axes match to 1e-9. Throws
// std::runtime_error in a build without Ceres.
GhSolution FollowHumerusNumerically(const GhRows& rows, const Eigen::Vector3d& humerus,
                                    const Eigen::Vector3d& elbow_axis, const std::array<double, 3>& start);

}  // namespace rehabopt::exoskeleton
