#pragma once
// The pelvis trajectory of paper 001, Eq. 12 (treadmill walking, period 2 s):
//   x = 25 sin(pi t + pi) mm,  y = 25 sin(2 pi t) mm,  theta = 5 sin(2 pi t) deg.
#include <Eigen/Core>

namespace rehabopt::cable_robot {

struct GaitState {
  Eigen::Vector3d pose;          // m, m, rad
  Eigen::Vector3d twist;         // m/s, m/s, rad/s
  Eigen::Vector3d acceleration;  // m/s^2, m/s^2, rad/s^2
};

GaitState PaperGait(double t);
inline constexpr double kPaperGaitPeriod = 2.0;  // s

}  // namespace rehabopt::cable_robot
