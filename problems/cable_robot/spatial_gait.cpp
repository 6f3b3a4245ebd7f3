#include "problems/cable_robot/spatial_gait.hpp"

#include <Eigen/Geometry>
#include <cmath>
#include <numbers>

#include "problems/cable_robot/spatial_cable_robot.hpp"

namespace rehabopt::cable_robot {

void AngularRates(const Eigen::Vector3d& q, const Eigen::Vector3d& dq, const Eigen::Vector3d& ddq,
                  Eigen::Vector3d& omega, Eigen::Vector3d& alpha) {
  // omega = yaw' z + pitch' Rz y + roll' Rz Ry x: each rate about its axis as the axes stand
  // after the rotations before it; a moving axis e turns at the rates before it, e' = w x e.
  const Eigen::Vector3d z = Eigen::Vector3d::UnitZ();
  const Eigen::Matrix3d rz = Eigen::AngleAxisd(q[2], z).toRotationMatrix();
  const Eigen::Vector3d y1 = rz.col(1);
  const Eigen::Vector3d x2 = rz * Eigen::AngleAxisd(q[1], Eigen::Vector3d::UnitY()).toRotationMatrix().col(0);
  const Eigen::Vector3d w1 = dq[2] * z, w2 = w1 + dq[1] * y1;
  omega = w2 + dq[0] * x2;
  alpha = ddq[2] * z + ddq[1] * y1 + dq[1] * w1.cross(y1) + ddq[0] * x2 + dq[0] * w2.cross(x2);
}

SpatialGaitState SpatialGait::At(double t) const {
  const double w = 2 * std::numbers::pi / period;
  // Each coordinate A sin(k w t + phase): its value, rate and acceleration.
  struct Harmonic {
    int k;
    double phase;
  };
  const Harmonic harmonics[6] = {{1, std::numbers::pi}, {2, 0}, {2, std::numbers::pi / 2}, {2, 0}, {1, 0}, {2, 0}};
  double q[6], dq[6], ddq[6];
  for (int c = 0; c < 6; ++c) {
    const double a = c < 3 ? amplitude[c] : angle_amplitude[c - 3], f = harmonics[c].k * w;
    const double arg = f * t + harmonics[c].phase;
    q[c] = a * std::sin(arg), dq[c] = a * f * std::cos(arg), ddq[c] = -a * f * f * std::sin(arg);
  }
  SpatialGaitState s;
  s.position << q[0], q[1], q[2];
  s.velocity << dq[0], dq[1], dq[2];
  s.acceleration << ddq[0], ddq[1], ddq[2];
  s.angles << q[3], q[4], q[5];
  s.rotation = RollPitchYaw(q[3], q[4], q[5]);
  AngularRates(s.angles, {dq[3], dq[4], dq[5]}, {ddq[3], ddq[4], ddq[5]}, s.omega, s.alpha);
  return s;
}

}  // namespace rehabopt::cable_robot
