#pragma once
// Standard Denavit-Hartenberg transforms: T = Rz(theta) Tz(d) Tx(a) Rx(alpha).
#include <Eigen/Geometry>

namespace rehabopt {

struct DhRow {
  double theta_offset;  // rad: the row's constant theta (or a joint's offset)
  double d;             // m
  double a;             // m
  double alpha;         // rad
};

Eigen::Isometry3d DhTransform(const DhRow& row, double joint_angle);

}  // namespace rehabopt
