#pragma once
// Target motions for the posture follower (issue 13): ISB angles back from a humerus
// orientation, paths of postures checked densely between their waypoints, and the human
// motion of the paper's 5 s joint trajectory.
#include <Eigen/Core>
#include <algorithm>
#include <cstddef>
#include <numbers>
#include <vector>

#include "problems/exoskeleton/arm.hpp"
#include "problems/exoskeleton/arm_follower.hpp"

namespace rehabopt::exoskeleton {

// The humerus's axes in the base frame for a posture: `up` (from the elbow up the arm) and
// the elbow's axis; ArmFollower::Follow starts from them.
void HumerusAxes(const ArmPosture& posture, Eigen::Vector3d& up, Eigen::Vector3d& elbow_axis);

// The posture angles (ArmPosture) of a humerus orientation (unit, orthogonal axes in the
// base frame) and an elbow flexion: the inverse of HumerusAxes. Elevation in [0, 180] deg,
// plane and axial rotation in (-180, 180] deg; with the arm hanging (elevation below 1e-9
// rad) the plane is 0 (the axial rotation does not depend on it there).
ArmPosture PostureOf(const Eigen::Vector3d& up, const Eigen::Vector3d& elbow_axis, double elbow_flexion);

// Postures to follow: lone postures and paths, each a run of waypoints. A path counts as
// followed only if every waypoint and every posture between consecutive waypoints (linear in
// the ISB angles, no angle moving more than `step` between checked postures) is.
struct TargetSet {
  std::vector<ArmPosture> postures;  // every posture to check, each path's in order
  std::vector<std::size_t> starts;   // target k is postures[starts[k], starts[k + 1])
  std::size_t size() const { return starts.size() - 1; }
  bool MovesWrist() const {
    return std::any_of(postures.begin(), postures.end(), [](const ArmPosture& a) { return a.MovesWrist(); });
  }
};
class TargetSetBuilder {
 public:
  TargetSetBuilder() : set_{{}, {0}} {}
  // Appends one target: a lone posture (one waypoint) or a path, checked every `step` (rad,
  // > 0). Throws std::length_error, adding nothing, when the set would hold more than
  // `max_postures` postures.
  void Add(const std::vector<ArmPosture>& waypoints, double step, std::size_t max_postures);
  // How many postures Add would check for these waypoints (a double: it may be huge).
  static double Postures(const std::vector<ArmPosture>& waypoints, double step);
  const TargetSet& set() const { return set_; }

 private:
  TargetSet set_;
};

// The paper's trajectory (section 3.3, Eqs. 19-20): D-H angles quintic from theta0 to thetaf
// at rest at both ends; theta0 lists six values for seven joints (the seventh taken as 0),
// thetaf prints theta4 before theta3 (assigned by name).
inline constexpr double kDegree = std::numbers::pi / 180;
inline constexpr ArmJoints kPaperTrajectoryStart{0, 112 * kDegree, -139 * kDegree, 0, 0, 0, 0};
inline constexpr ArmJoints kPaperTrajectoryEnd{15 * kDegree, 158 * kDegree, -83 * kDegree, 0, 45 * kDegree, 30 * kDegree, 0};

// The human motion of a joint trajectory of the paper's mechanism (GH offset 30, 45 deg):
// at `samples` equal time steps from start to end, the humerus orientation that its GH
// joints give, the elbow's flexion (D-H theta7 less its zero, 0) and the hand as theta9 and
// theta10 turn it (the handle joint at rest: forearm rotation, wrist flexion and deviation).
// The girdle joint is not carried over: the human's girdle follows the rhythm. samples >= 2.
std::vector<ArmPosture> PaperMechanismMotion(const ArmJoints& start, const ArmJoints& end, int samples);

}  // namespace rehabopt::exoskeleton
