#pragma once
// The checks every cable robot's layout passes, planar (2 rows) or spatial (3 rows): finite
// coordinates, tension limits 0 <= t_min <= t_max, t_max > 0 (the common ones and each
// cable's), and no two anchors in one place. Each throws std::invalid_argument naming what
// is wrong.
#include <Eigen/Core>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "problems/common/parameters.hpp"

namespace rehabopt::cable_robot {

// Each cable's own tension limits as parameters, t_min_i and t_max_i (i = 1 .. cables), after
// the common t_min and t_max, which they take when a study leaves them out.
inline void AppendCableTensionLimits(int cables, std::vector<ParameterSpec>& list) {
  for (int i = 1; i <= cables; ++i) {
    const std::string n = std::to_string(i);
    list.push_back({"t_min_" + n, Quantity::kForce, 0.0, 1e5, "smallest allowed tension of cable " + n + " (default t_min)",
                    "t_min"});
    list.push_back({"t_max_" + n, Quantity::kForce, 0.0, 1e5, "largest allowed tension of cable " + n + " (default t_max)",
                    "t_max"});
  }
}

inline void CheckTensionLimits(double t_min, double t_max, const std::string& whose) {
  if (!(std::isfinite(t_min) && std::isfinite(t_max) && t_min >= 0 && t_min <= t_max && t_max > 0)) {
    throw std::invalid_argument(whose + "tension limits must satisfy 0 <= t_min <= t_max, t_max > 0, got t_min = " +
                                std::to_string(t_min) + " N, t_max = " + std::to_string(t_max) + " N");
  }
}

// Each cable's limits: `lower` and `upper` as given, or the common t_min and t_max for
// every cable where they are empty; checked.
inline void CableTensionLimits(Eigen::Index cables, double t_min, double t_max, Eigen::VectorXd& lower,
                               Eigen::VectorXd& upper) {
  CheckTensionLimits(t_min, t_max, "");
  if (lower.size() == 0) lower = Eigen::VectorXd::Constant(cables, t_min);
  if (upper.size() == 0) upper = Eigen::VectorXd::Constant(cables, t_max);
  if (lower.size() != cables || upper.size() != cables) {
    throw std::invalid_argument(std::to_string(cables) + " cables but " + std::to_string(lower.size()) + " and " +
                                std::to_string(upper.size()) + " per-cable tension limits");
  }
  for (Eigen::Index i = 0; i < cables; ++i) CheckTensionLimits(lower[i], upper[i], "cable " + std::to_string(i + 1) + "'s ");
}

template <typename Points>
void CheckCablePoints(const Points& anchors, const Points& attachments) {
  if (!anchors.allFinite() || !attachments.allFinite()) throw std::invalid_argument("cable points must be finite numbers");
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
