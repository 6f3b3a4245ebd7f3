#pragma once
// Spatial (6-DOF) cable-driven parallel robot: a platform with pose (position p, rotation R)
// pulled by m >= 7 cables from frame anchors A_i to platform attachments B_i (platform
// coordinates). The conventions of the planar robot, in 3-D: L_i = A_i - (p + R B_i) points
// from the platform to the frame, u_i = L_i / l_i, r_i = R B_i, and the structure matrix
// (6 x m) has columns [u_i; r_i x u_i], so that S T = w balances the wrench (force, moment
// about p) the cables must apply. Orientation in the study and the evaluators: fixed-axis
// roll, pitch, yaw (about x, then y, then z of the frame), R = Rz(yaw) Ry(pitch) Rx(roll).
// Model/Data split: the model is immutable, Data is per-thread scratch.
#include <Eigen/Core>
#include <array>
#include <span>
#include <vector>

#include "problems/common/parameters.hpp"

namespace rehabopt::cable_robot {

// How a robot keeps its cables taut: fully constrained (wrench closure: some cable pulls
// back against every other, so m >= n + 1 = 7 and the anchors surround the platform), or
// suspended (gravity does, through the required wrenches: 6 cables suffice and the anchors
// may lie in one plane, e.g. a ceiling).
enum class Suspension { kFullyConstrained, kSuspended };

struct SpatialCableRobot {
  // The upper bound keeps the capacity hyperplanes, C(m, 5) per pose, at most 792.
  static constexpr int kMinCables = 7;           // fully constrained
  static constexpr int kMinSuspendedCables = 6;  // suspended: fewer leave the pose to equilibrium, not modelled
  static constexpr int kMaxCables = 12;

  Eigen::Matrix3Xd anchors;      // A_i in the frame, one column per cable
  Eigen::Matrix3Xd attachments;  // B_i in the platform frame
  double t_min = 0.0;            // N: the common limits ...
  double t_max = 0.0;            // N
  Eigen::VectorXd t_lower;       // N: ... and each cable's, the common ones unless set per cable
  Eigen::VectorXd t_upper;

  int num_cables() const { return static_cast<int>(anchors.cols()); }

  // Checks the layout; throws std::invalid_argument naming what is wrong: a cable count out
  // of range (with why), unequal counts, non-finite coordinates, coincident anchors, anchors
  // in one plane (fully constrained only: no frame around the platform), attachments on one
  // line (S rank-deficient at every pose), bad limits.
  // Empty t_lower / t_upper: the common limits for every cable.
  static SpatialCableRobot Make(Eigen::Matrix3Xd anchors, Eigen::Matrix3Xd attachments, double t_min, double t_max,
                                Suspension suspension = Suspension::kFullyConstrained, Eigen::VectorXd t_lower = {},
                                Eigen::VectorXd t_upper = {});
};

// A spatial problem's shape: its cable count and how it is held.
struct SpatialShape {
  int cables = SpatialCableRobot::kMinCables;
  Suspension suspension = Suspension::kFullyConstrained;
};

// The parameters of a spatial robot with `cables` cables: anchor_i_x/_y/_z,
// attachment_i_x/_y/_z (i = 1 .. cables), then t_min, t_max, then each cable's t_min_i,
// t_max_i (the common ones unless a study sets them); and the robot of a parameter
// vector in that order (throws std::invalid_argument for the wrong length or an invalid robot).
std::vector<ParameterSpec> SpatialParameters(int cables);
SpatialCableRobot SpatialRobotFrom(const SpatialShape& shape, std::span<const double> params);

// R = Rz(yaw) Ry(pitch) Rx(roll) (sines and cosines by FastSinCos, to about 1 ulp).
Eigen::Matrix3d RollPitchYaw(double roll, double pitch, double yaw);

struct SpatialCableData {
  explicit SpatialCableData(const SpatialCableRobot& robot);
  Eigen::Matrix3Xd r;          // R B_i
  Eigen::Matrix3Xd u;          // unit vectors to the anchors
  Eigen::VectorXd length;      // l_i
  Eigen::Matrix<double, 6, Eigen::Dynamic> structure;  // S (6 x m)
};

// The cables and the structure matrix at pose (p, R). False when a cable has zero length.
bool InverseKinematics(const SpatialCableRobot& robot, SpatialCableData& data, const Eigen::Vector3d& position,
                       const Eigen::Matrix3d& rotation);

// Cable speeds for the platform twist (v of p, angular velocity omega, both in the frame),
// after InverseKinematics: l'_i = -u_i . (v + omega x r_i), i.e. -S^T [v; omega].
Eigen::VectorXd CableSpeeds(const SpatialCableData& data, const Eigen::Vector3d& v, const Eigen::Vector3d& omega);
// Cable accelerations for that twist and its derivative (a of p, angular acceleration alpha),
// the planar Eqs. 5-11 in space: with P'_i = v + omega x r_i and
// P''_i = a + alpha x r_i + omega x (omega x r_i), l''_i = -u_i . P''_i + (|P'_i|^2 - l'_i^2) / l_i.
Eigen::VectorXd CableAccelerations(const SpatialCableData& data, const Eigen::Vector3d& v, const Eigen::Vector3d& omega,
                                   const Eigen::Vector3d& a, const Eigen::Vector3d& alpha);

using Wrench6 = Eigen::Matrix<double, 6, 1>;  // force, then moment about the platform's point

// Every wrench of the box centre +- half (component-wise) is balanced by tensions within
// each cable's [t_min_i, t_max_i] (widened by 1e-12 (1 + max t_max_i), as the planar tests): exact, after
// InverseKinematics. The capacity hyperplanes' test (C(m, 5) of them), computed in the null
// space of S: the same verdict at a fraction of the cost (spatial_cable_robot.cpp).
bool WrenchBoxFeasible(const SpatialCableRobot& robot, const SpatialCableData& data, const Wrench6& centre,
                       const Wrench6& half);

// InverseKinematics and WrenchBoxFeasible at kLanes poses at once, for the Monte-Carlo
// kernels: the kinematics, the QR of S' and the sufficient test run on all lanes in vector
// instructions (an AVX2 copy is picked at load time where the CPU has it), and the lanes
// that test leaves open go through the exact test one by one. The one-pose functions run
// the same arithmetic (the same inline formulas, the same lane kernel), so the verdicts are
// theirs, bit for bit (tested).
class SpatialLanes {
 public:
  static constexpr int kLanes = 8;
  using Poses = std::array<std::array<double, kLanes>, 6>;  // x, y, z (m), roll, pitch, yaw (rad)

  // Keeps a reference to the robot.
  SpatialLanes(const SpatialCableRobot& robot, const Wrench6& centre, const Wrench6& half);
  // feasible[l], for the first `count` lanes: InverseKinematics at pose l at
  // RollPitchYaw(roll, pitch, yaw) succeeds and WrenchBoxFeasible holds there.
  void Test(const Poses& pose, int count, std::array<bool, kLanes>& feasible) const;

 private:
  const SpatialCableRobot& robot_;
  Wrench6 centre_, half_;
};

}  // namespace rehabopt::cable_robot
