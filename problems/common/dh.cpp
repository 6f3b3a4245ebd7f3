#include "problems/common/dh.hpp"

#include <cmath>

namespace rehabopt {

Eigen::Isometry3d DhTransform(const DhRow& row, double q) {
  const double th = row.theta_offset + q;
  const double ct = std::cos(th), st = std::sin(th), ca = std::cos(row.alpha), sa = std::sin(row.alpha);
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() << ct, -st * ca, st * sa, st, ct * ca, -ct * sa, 0, sa, ca;
  t.translation() << row.a * ct, row.a * st, row.d;
  return t;
}

}  // namespace rehabopt
