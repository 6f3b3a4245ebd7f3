#pragma once
// How much of a segment lies inside a convex region given by half-spaces: the length a cable
// runs through a platform's body (planar: a polygon's edges; spatial: a polyhedron's faces).
#include <Eigen/Core>
#include <algorithm>

namespace rehabopt {

// The length of the segment p + t d, t in [0, 1], strictly inside the convex region of the
// half-spaces, one per column (normal, then offset c: inside when n . x > c), by clipping t
// against each.
template <int Dim>
double LengthInsideConvex(const Eigen::Matrix<double, Dim + 1, Eigen::Dynamic>& halfspaces,
                          const Eigen::Matrix<double, Dim, 1>& p, const Eigen::Matrix<double, Dim, 1>& d) {
  double lo = 0, hi = 1;
  for (Eigen::Index k = 0; k < halfspaces.cols() && lo < hi; ++k) {
    const Eigen::Matrix<double, Dim, 1> n = halfspaces.col(k).template head<Dim>();
    const double f0 = n.dot(p) - halfspaces(Dim, k), f1 = n.dot(d);
    if (f1 > 0) {
      lo = std::max(lo, -f0 / f1);
    } else if (f1 < 0) {
      hi = std::min(hi, -f0 / f1);
    } else if (f0 <= 0) {
      return 0;
    }
  }
  return hi > lo ? (hi - lo) * d.norm() : 0.0;
}

}  // namespace rehabopt
