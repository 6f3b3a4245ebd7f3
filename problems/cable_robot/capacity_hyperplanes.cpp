#include "problems/cable_robot/capacity_hyperplanes.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <vector>

namespace rehabopt::cable_robot {

CapacityHyperplanes CapacityHyperplanesOf(const Eigen::MatrixXd& s, const Eigen::VectorXd& t_min,
                                          const Eigen::VectorXd& t_max) {
  const Eigen::Index n = s.rows(), m = s.cols();
  CapacityHyperplanes h;
  h.centre = s * (0.5 * (t_min + t_max));
  const Eigen::VectorXd half_range = 0.5 * (t_max - t_min);
  const double scale = s.cwiseAbs().maxCoeff();
  if (m < n || Eigen::FullPivLU<Eigen::MatrixXd>(s).rank() < n) return h;
  h.full_rank = true;
  std::vector<Eigen::VectorXd> normals;
  std::vector<Eigen::Index> pick(static_cast<std::size_t>(n - 1));
  for (Eigen::Index k = 0; k < n - 1; ++k) pick[k] = k;
  Eigen::MatrixXd columns(n, n - 1);
  for (bool more = true; more;) {
    for (Eigen::Index k = 0; k < n - 1; ++k) columns.col(k) = s.col(pick[k]);
    Eigen::VectorXd c;
    if (n == 3) {
      c = Eigen::Vector3d(columns.col(0)).cross(Eigen::Vector3d(columns.col(1)));
      if (c.norm() <= 1e-12 * scale * scale) c.resize(0);  // parallel columns span no facet
    } else {
      const Eigen::FullPivLU<Eigen::MatrixXd> lu(columns.transpose());
      if (lu.rank() == n - 1) c = lu.kernel().col(0);
    }
    if (c.size() == n) normals.push_back(c.normalized());
    // The next (n - 1)-subset of the m columns, in lexicographic order.
    more = false;
    for (Eigen::Index k = n - 2; k >= 0; --k) {
      if (pick[k] < m - (n - 1) + k) {
        ++pick[k];
        for (Eigen::Index j = k + 1; j < n - 1; ++j) pick[j] = pick[j - 1] + 1;
        more = true;
        break;
      }
    }
  }
  h.normals.resize(n, static_cast<Eigen::Index>(normals.size()));
  for (std::size_t k = 0; k < normals.size(); ++k) h.normals.col(static_cast<Eigen::Index>(k)) = normals[k];
  const Eigen::MatrixXd along = (h.normals.transpose() * s).cwiseAbs();  // |c.s_i|
  h.spread = along.rowwise().sum();
  h.reach = along * half_range;
  h.half_range = half_range.minCoeff();
  return h;
}

double CapacityMargin(const CapacityHyperplanes& h, const Eigen::VectorXd& w) {
  if (!h.full_rank) return -INFINITY;
  return (h.reach - (h.normals.transpose() * (w - h.centre)).cwiseAbs()).minCoeff();
}

double TensionMargin(const CapacityHyperplanes& h, const Eigen::VectorXd& w) {
  if (!h.full_rank) return -INFINITY;
  const Eigen::ArrayXd along = (h.normals.transpose() * (w - h.centre)).cwiseAbs().array();
  return std::min(h.half_range, ((h.reach.array() - along) / h.spread.array()).minCoeff());
}

double CapacityMarginOfBox(const CapacityHyperplanes& h, const Eigen::VectorXd& centre, const Eigen::VectorXd& half) {
  if (!h.full_rank) return -INFINITY;
  const Eigen::VectorXd along = (h.normals.transpose() * (centre - h.centre)).cwiseAbs() +
                                h.normals.transpose().cwiseAbs() * half.cwiseAbs();
  return (h.reach - along).minCoeff();
}

}  // namespace rehabopt::cable_robot
