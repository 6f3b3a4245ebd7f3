#pragma once
// Wrench feasibility without an LP per wrench: hyperplane shifting (Gouttefarde & Gosselin,
// IEEE T-RO 22(3), 2006; Bouchard, Gosselin & Moore, ASME J. Mech. Robot. 2(1), 2010). The
// wrenches that tensions within each cable's [t_min_i, t_max_i] apply, {S T}, form a
// zonotope: its centre is S t_mid and its generators are the columns s_i times
// h_i = (t_max_i - t_min_i) / 2. Each facet is parallel to n - 1 linearly independent
// columns; with c the unit normal to them, the zonotope is
// { w : |c.(w - S t_mid)| <= sum_i h_i |c.s_i| } over all such c. Exact, for any n (3
// planar, 6 spatial) and m >= n cables; C(m, n - 1) normals per pose.
#include <Eigen/Core>

namespace rehabopt::cable_robot {

struct CapacityHyperplanes {
  bool full_rank = false;   // S has rank n (else the set is flat: no full wrench is feasible)
  Eigen::MatrixXd normals;  // n x K unit normals
  Eigen::VectorXd spread;   // K: sum_i |c.s_i| along each normal c
  Eigen::VectorXd reach;    // K: the zonotope's half-width along each normal, sum_i h_i |c.s_i|
  Eigen::VectorXd centre;   // S t_mid
  double half_range = 0;    // the smallest h_i
};

CapacityHyperplanes CapacityHyperplanesOf(const Eigen::MatrixXd& structure, const Eigen::VectorXd& t_min,
                                          const Eigen::VectorXd& t_max);
// With the same limits for every cable.
inline CapacityHyperplanes CapacityHyperplanesOf(const Eigen::MatrixXd& structure, double t_min, double t_max) {
  const Eigen::Index m = structure.cols();
  return CapacityHyperplanesOf(structure, Eigen::VectorXd::Constant(m, t_min), Eigen::VectorXd::Constant(m, t_max));
}

// min over the facets of reach - |c.(w - centre)|: >= 0 iff some tensions within the limits
// balance w (in N along the worst facet's normal; -infinity when S lacks rank n).
double CapacityMargin(const CapacityHyperplanes& h, const Eigen::VectorXd& wrench);

// The tension margin of w, the margin LP's optimum (tension_lp.hpp) without an LP: the
// largest s such that tensions within [t_min_i + s, t_max_i - s] balance w. Those wrenches
// are the zonotope with generators (h_i - s) s_i and the same facets, so
//   s = min(min_i h_i, min over the facets of (reach_c - |c.(w - centre)|) / spread_c)
// (N; -infinity when S lacks rank n).
double TensionMargin(const CapacityHyperplanes& h, const Eigen::VectorXd& wrench);

// The same for every wrench of the box centre +- half (component-wise) at once, from the
// box's support function: >= 0 iff every wrench of the box is feasible.
double CapacityMarginOfBox(const CapacityHyperplanes& h, const Eigen::VectorXd& centre, const Eigen::VectorXd& half);

}  // namespace rehabopt::cable_robot
