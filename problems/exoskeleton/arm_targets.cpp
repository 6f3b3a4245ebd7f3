#include "problems/exoskeleton/arm_targets.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "problems/common/quintic.hpp"

namespace rehabopt::exoskeleton {
namespace {
Eigen::Matrix3d Ry(double a) { return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitY()).toRotationMatrix(); }
Eigen::Matrix3d Rx(double a) { return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitX()).toRotationMatrix(); }
}  // namespace

void HumerusAxes(const ArmPosture& a, Eigen::Vector3d& up, Eigen::Vector3d& elbow_axis) {
  const Eigen::Matrix3d r = Ry(a.plane_of_elevation) * Rx(-a.elevation) * Ry(a.axial_rotation - a.plane_of_elevation);
  up = r.col(1);
  elbow_axis = r.col(2);
}

ArmPosture PostureOf(const Eigen::Vector3d& up, const Eigen::Vector3d& elbow_axis, double elbow_flexion) {
  ArmPosture a;
  a.elbow_flexion = elbow_flexion;
  a.elevation = std::acos(std::clamp(up.y(), -1.0, 1.0));
  // up = Ry(plane) Rx(-elevation) e_y = (-sin e sin p, cos e, -sin e cos p).
  a.plane_of_elevation = a.elevation < 1e-9 ? 0.0 : std::atan2(-up.x(), -up.z());
  // The elbow axis is Ry(plane) Rx(-elevation) (sin r, 0, cos r), r ISB's third angle.
  const Eigen::Vector3d v = (Ry(a.plane_of_elevation) * Rx(-a.elevation)).transpose() * elbow_axis;
  a.axial_rotation = std::remainder(std::atan2(v.x(), v.z()) + a.plane_of_elevation, 2 * std::numbers::pi);
  return a;
}

namespace {
// The pieces a path's leg from a to b is cut into: no angle moves more than step in one.
double Pieces(const ArmPosture& a, const ArmPosture& b, double step) {
  const double widest = std::max({std::abs(b.plane_of_elevation - a.plane_of_elevation), std::abs(b.elevation - a.elevation),
                                  std::abs(b.axial_rotation - a.axial_rotation), std::abs(b.elbow_flexion - a.elbow_flexion),
                                  std::abs(b.forearm_rotation - a.forearm_rotation), std::abs(b.wrist_flexion - a.wrist_flexion),
                                  std::abs(b.wrist_deviation - a.wrist_deviation)});
  return std::max(1.0, std::ceil(widest / step - 1e-9));  // 10 deg / 1 deg in radians is 10.000000000000002
}
}  // namespace

double TargetSetBuilder::Postures(const std::vector<ArmPosture>& waypoints, double step) {
  if (waypoints.empty()) return 0;
  double n = 1;  // a double: a tiny step must not wrap a count
  for (std::size_t w = 1; w < waypoints.size(); ++w) n += Pieces(waypoints[w - 1], waypoints[w], step);
  return n;
}

void TargetSetBuilder::Add(const std::vector<ArmPosture>& waypoints, double step, std::size_t max_postures) {
  if (waypoints.empty()) return;
  const double needed = Postures(waypoints, step);
  std::vector<ArmPosture>& out = set_.postures;
  if (static_cast<double>(out.size()) + needed > static_cast<double>(max_postures)) {
    throw std::length_error("more than " + std::to_string(max_postures) + " postures to check");
  }
  out.push_back(waypoints[0]);
  for (std::size_t w = 1; w < waypoints.size(); ++w) {
    const ArmPosture& a = waypoints[w - 1];
    const ArmPosture& b = waypoints[w];
    const auto n = static_cast<long long>(Pieces(a, b, step));
    for (long long i = 1; i <= n; ++i) {
      const double s = static_cast<double>(i) / static_cast<double>(n);
      auto at = [s](double from, double to) { return from + s * (to - from); };
      out.push_back({at(a.plane_of_elevation, b.plane_of_elevation), at(a.elevation, b.elevation),
                     at(a.axial_rotation, b.axial_rotation), at(a.elbow_flexion, b.elbow_flexion),
                     at(a.forearm_rotation, b.forearm_rotation), at(a.wrist_flexion, b.wrist_flexion),
                     at(a.wrist_deviation, b.wrist_deviation)});
    }
  }
  set_.starts.push_back(out.size());
}

std::vector<ArmPosture> PaperMechanismMotion(const ArmJoints& start, const ArmJoints& end, int samples) {
  if (samples < 2) throw std::invalid_argument("a motion needs at least 2 samples");
  const GhRows rows = GhRowsFor(std::numbers::pi / 6, std::numbers::pi / 4);
  // The wrist's axes at the zero posture (the lengths do not turn them), theta9 then theta10.
  ArmPose zero;
  ArmForwardKinematics(ArmDimensions{}, ArmJointZeros(ArmDimensions{}), zero);
  std::vector<QuinticSegment> joints;
  for (int j = 0; j < kArmJoints; ++j) joints.emplace_back(QuinticState{start[j], 0, 0}, QuinticState{end[j], 0, 0}, 1.0);
  std::vector<ArmPosture> motion;
  for (int i = 0; i < samples; ++i) {
    const double t = static_cast<double>(i) / (samples - 1);
    const GhFrames f = GhFramesAt(rows, {joints[1].At(t).position, joints[2].At(t).position, joints[3].At(t).position});
    // Frame 1 is the base turned by Rx(-90 deg): (x, y, z)_1 = (x, -z, y)_base.
    auto to_base = [](const Eigen::Vector3d& v) { return Eigen::Vector3d(v.x(), v.z(), -v.y()); };
    motion.push_back(PostureOf(to_base(f.humerus), to_base(f.elbow_axis), joints[4].At(t).position));
    // The hand as the wrist turns it, the handle joint (if any) at rest.
    const Eigen::Matrix3d hand = (Eigen::AngleAxisd(joints[5].At(t).position, zero.axes[5]) *
                                  Eigen::AngleAxisd(joints[6].At(t).position, zero.axes[6]))
                                     .toRotationMatrix();
    SetHandAngles(hand, motion.back());
  }
  return motion;
}

}  // namespace rehabopt::exoskeleton
