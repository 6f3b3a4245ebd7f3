#pragma once
// The checks every cable robot's layout passes, planar (2 rows) or spatial (3 rows): finite
// coordinates, tension limits 0 <= t_min <= t_max, t_max > 0, and no two anchors in one
// place. Each throws std::invalid_argument naming what is wrong.
#include <Eigen/Core>
#include <cmath>
#include <stdexcept>
#include <string>

namespace rehabopt::cable_robot {

template <typename Points>
void CheckCablePoints(const Points& anchors, const Points& attachments, double t_min, double t_max) {
  if (!anchors.allFinite() || !attachments.allFinite()) throw std::invalid_argument("cable points must be finite numbers");
  if (!(std::isfinite(t_min) && std::isfinite(t_max) && t_min >= 0 && t_min <= t_max && t_max > 0)) {
    throw std::invalid_argument("tension limits must satisfy 0 <= t_min <= t_max, t_max > 0, got t_min = " +
                                std::to_string(t_min) + " N, t_max = " + std::to_string(t_max) + " N");
  }
  for (Eigen::Index i = 0; i < anchors.cols(); ++i) {
    for (Eigen::Index j = i + 1; j < anchors.cols(); ++j) {
      if ((anchors.col(i) - anchors.col(j)).norm() < 1e-9) {
        std::string at;
        for (Eigen::Index k = 0; k < anchors.rows(); ++k) at.append(k ? ", " : "(").append(std::to_string(anchors(k, i)));
        throw std::invalid_argument("anchors " + std::to_string(i + 1) + " and " + std::to_string(j + 1) +
                                    " coincide at " + at + ") m");
      }
    }
  }
}

}  // namespace rehabopt::cable_robot
