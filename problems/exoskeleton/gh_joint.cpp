#include "problems/exoskeleton/gh_joint.hpp"

#include <Eigen/Geometry>
#include <cassert>
#include <cmath>
#include <numbers>

namespace rehabopt::exoskeleton {

const std::vector<ParameterSpec>& GhJointParameters() {
  constexpr double pi = std::numbers::pi;
  static const std::vector<ParameterSpec> list{{"alpha", Quantity::kAngle, -pi, pi, "azimuth of the axis-1 offset (Fig. 4b)"},
      {"beta", Quantity::kAngle, -pi / 2, pi / 2, "elevation of the axis-1 offset (Fig. 4b)"}};
  return list;
}

GhOffset GhOffsetFrom(std::span<const double> p) {
  CheckParameterCount(p, GhJointParameters().size(), "exoskeleton.gh_joint");
  return {p[0], p[1]};
}
namespace {
constexpr double kPi = std::numbers::pi;

Eigen::Matrix3d Rot(const Eigen::Vector3d& axis, double angle) {
  return Eigen::AngleAxisd(angle, axis).toRotationMatrix();
}

// Integral of |sin t| from 0 to u, continuous for every real u.
double IntegralAbsSin(double u) {
  const double k = std::floor(u / kPi);
  return 2.0 * k + 1.0 - std::cos(u - k * kPi);
}
}  // namespace

GhJointModel GhJointModel::Orthogonal() {
  return {Eigen::Vector3d(-1, 0, 0), Eigen::Vector3d(0, -1, 0), Eigen::Vector3d(0, 0, 1)};
}

GhJointModel GhJointModel::WithOffsetAxis1(double alpha, double beta) {
  const Eigen::Vector3d a1(-std::cos(alpha) * std::cos(beta), -std::sin(alpha) * std::cos(beta),
                           -std::sin(beta));
  return {a1, Eigen::Vector3d(0, -1, 0), Eigen::Vector3d(0, 0, 1)};
}

Eigen::Matrix3d GhOrientation(const GhJointModel& m, const Eigen::Vector3d& q) {
  return Rot(m.axis1, q[0]) * Rot(m.axis2, q[1]) * Rot(m.axis3, q[2]);
}

Eigen::Matrix3d GhJacobian(const GhJointModel& m, const Eigen::Vector3d& q) {
  const Eigen::Matrix3d r1 = Rot(m.axis1, q[0]);
  const Eigen::Matrix3d r12 = r1 * Rot(m.axis2, q[1]);
  Eigen::Matrix3d j;
  j.col(0) = m.axis1;
  j.col(1) = r1 * m.axis2;
  j.col(2) = r12 * m.axis3;
  return j;
}

double FlexionDeterminant::At(double theta2) const {
  return cos_coeff * std::cos(theta2) + sin_coeff * std::sin(theta2);
}

double FlexionDeterminant::Amplitude() const { return std::hypot(cos_coeff, sin_coeff); }

bool FlexionDeterminant::IsIdenticallyZero() const { return Amplitude() < 1e-14; }

FlexionDeterminant GhFlexionDeterminant(const GhJointModel& m) {
  const Eigen::Vector3d a2xa3 = m.axis2.cross(m.axis3);
  return {m.axis1.dot(a2xa3), m.axis1.dot(m.axis2.cross(a2xa3))};
}

std::vector<double> SingularFlexionAngles(const FlexionDeterminant& det, double lo, double hi) {
  std::vector<double> out;
  if (det.IsIdenticallyZero() || hi < lo) return out;
  // c cos t + s sin t = 0  <=>  t = atan2(-c, s) + k pi.
  const double base = std::atan2(-det.cos_coeff, det.sin_coeff);
  for (double k = std::ceil((lo - base) / kPi); base + k * kPi <= hi; k += 1.0) {
    out.push_back(base + k * kPi);
  }
  return out;
}

FlexionDeterminantStats AbsDeterminantStats(const FlexionDeterminant& det, double lo, double hi) {
  assert(lo <= hi);
  FlexionDeterminantStats s;
  const bool crosses_zero = !SingularFlexionAngles(det, lo, hi).empty() || det.IsIdenticallyZero();
  s.min_abs = crosses_zero ? 0.0 : std::min(std::abs(det.At(lo)), std::abs(det.At(hi)));
  if (hi - lo < 1e-15) {
    s.mean_abs = std::abs(det.At(lo));
    return s;
  }
  // c cos t + s sin t = R sin(t + phi), R sin phi = c, R cos phi = s.
  const double r = det.Amplitude();
  const double phi = std::atan2(det.cos_coeff, det.sin_coeff);
  s.mean_abs = r * (IntegralAbsSin(hi + phi) - IntegralAbsSin(lo + phi)) / (hi - lo);
  return s;
}

}  // namespace rehabopt::exoskeleton
