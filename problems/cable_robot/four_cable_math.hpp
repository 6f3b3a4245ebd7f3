#pragma once
// The per-pose formulas of the workspace tests, on plain doubles and without branches,
// shared by the one-pose functions (planar_cable_robot.cpp, tension.cpp) and the
// several-points-at-once kernel (four_cable_lanes.hpp): one copy of the arithmetic, so
// that both give the same bits. Matrices are column-major: the structure matrix S (3 x m)
// is s[3 * i + row] for cable i.
#include <cmath>

namespace rehabopt::cable_robot::formulas {

// Eq. 3: attachment i at the pose, r = R(theta) P^B and P = r + (x, y).
inline void Attachment(double c, double s, double bx, double by, double x, double y, double& rx, double& ry,
                       double& px, double& py) {
  rx = c * bx - s * by, ry = s * bx + c * by;
  px = rx + x, py = ry + y;
}

// Eq. 4 and column i of S: L = A - P, l = |L|, u = L / l, S_i = (u, r x u). False for a
// zero-length cable (the values are then not usable).
inline bool Cable(double ax, double ay, double px, double py, double rx, double ry, double& lx, double& ly,
                  double& l, double& ux, double& uy, double& moment) {
  lx = ax - px, ly = ay - py;
  l = std::sqrt(lx * lx + ly * ly);
  const double inv = 1.0 / l;
  ux = lx * inv, uy = ly * inv;
  moment = rx * uy - ry * ux;
  return l >= 1e-12;
}

// Strictly inside the frame edge (nx, ny, c): nx x + ny y > c.
inline bool InsideEdge(double nx, double ny, double c, double px, double py) { return nx * px + ny * py > c; }

// The paper's test for one cable: its moment has the sign it has at the home pose.
inline bool SameSideAsHome(double moment, bool home_positive) {
  return (moment != 0.0) & ((moment > 0) == home_positive);  // & and |: no branches
}

inline double Det3(double a0, double a1, double a2, double b0, double b1, double b2, double c0, double c1, double c2) {
  return a0 * (b1 * c2 - b2 * c1) - a1 * (b0 * c2 - b2 * c0) + a2 * (b0 * c1 - b1 * c0);
}

// det [S_a S_b S_c] of three columns of a column-major 3 x 4 matrix.
inline double Det3(const double* s, int a, int b, int c) {
  return Det3(s[3 * a], s[3 * a + 1], s[3 * a + 2], s[3 * b], s[3 * b + 1], s[3 * b + 2], s[3 * c], s[3 * c + 1],
              s[3 * c + 2]);
}

// The null vector of S (3 x 4) by cofactors along a fourth row: S n = 0 (Laplace).
inline void NullVector(const double* s, double* n) {
  n[0] = Det3(s, 1, 2, 3), n[1] = -Det3(s, 0, 2, 3), n[2] = Det3(s, 0, 1, 3), n[3] = -Det3(s, 0, 1, 2);
}

inline double SquaredNorm(const double* n) { return ((n[0] * n[0] + n[1] * n[1]) + n[2] * n[2]) + n[3] * n[3]; }

// Wrench closure with 4 cables: the null vector strictly of one sign (relative tolerance).
inline bool Closure(const double* n) {
  const double a = std::abs(n[0]), b = std::abs(n[1]), c = std::abs(n[2]), d = std::abs(n[3]);
  const double ab = a > b ? a : b, cd = c > d ? c : d, big = ab > cd ? ab : cd;
  // 1e-12 max(1, big), written as max(1e-12 big, 1e-12): the same number (rounding is
  // monotone and 1e-12 * 1 is exact), in a form GCC's if-conversion takes.
  const double scaled = 1e-12 * big, tol = scaled > 1e-12 ? scaled : 1e-12;
  // Counted, not chained with && / ||: straight-line code for the vectoriser.
  const int positive = (n[0] > tol) + (n[1] > tol) + (n[2] > tol) + (n[3] > tol);
  const int negative = (n[0] < -tol) + (n[1] < -tol) + (n[2] < -tol) + (n[3] < -tol);
  return (positive == 4) | (negative == 4);
}

// Tensions T = t0 + lambda n within [lo_i, hi_i] balance w, for some lambda: t0 by Cramer's rule
// on the best-conditioned 3 x 3 minor (without the column of the largest |n_k|, whose
// determinant is n_k up to sign), then the lambda interval the limits allow is not empty.
// Branch-free: the minor's columns are picked with selects.
inline bool Feasible(const double* s, const double* n, const double* w, const double* lo, const double* hi) {
  const double a0 = std::abs(n[0]), a1 = std::abs(n[1]), a2 = std::abs(n[2]), a3 = std::abs(n[3]);
  int k = 0;  // the first index of the largest |n_i|
  double best = a0;
  k = a1 > best ? 1 : k, best = a1 > best ? a1 : best;
  k = a2 > best ? 2 : k, best = a2 > best ? a2 : best;
  k = a3 > best ? 3 : k;
  double ca[3], cb[3], cc[3];  // the columns other than k, in order
  for (int r = 0; r < 3; ++r) {
    ca[r] = k == 0 ? s[3 + r] : s[r];
    cb[r] = k <= 1 ? s[6 + r] : s[3 + r];
    cc[r] = k <= 2 ? s[9 + r] : s[6 + r];
  }
  const double inv_det = 1.0 / Det3(ca[0], ca[1], ca[2], cb[0], cb[1], cb[2], cc[0], cc[1], cc[2]);
  const double ta = Det3(w[0], w[1], w[2], cb[0], cb[1], cb[2], cc[0], cc[1], cc[2]) * inv_det;
  const double tb = Det3(ca[0], ca[1], ca[2], w[0], w[1], w[2], cc[0], cc[1], cc[2]) * inv_det;
  const double tc = Det3(ca[0], ca[1], ca[2], cb[0], cb[1], cb[2], w[0], w[1], w[2]) * inv_det;
  const double t0[4] = {k == 0 ? 0.0 : ta, k == 0 ? ta : (k == 1 ? 0.0 : tb), k <= 1 ? tb : (k == 2 ? 0.0 : tc),
                        k == 3 ? 0.0 : tc};
  // The interval of lambda: each cable's limits bound it unless n_i = 0, where t0_i itself
  // must be within them.
  double from = -INFINITY, to = INFINITY;
  bool ok = SquaredNorm(n) >= 1e-24;
  for (int i = 0; i < 4; ++i) {
    const bool zero = n[i] == 0.0;
    ok &= !zero | !((t0[i] < lo[i]) | (t0[i] > hi[i]));
    const double inv = 1.0 / n[i];
    const double l1 = (lo[i] - t0[i]) * inv, l2 = (hi[i] - t0[i]) * inv;
    const double mn = l2 < l1 ? l2 : l1, mx = l1 < l2 ? l2 : l1;  // std::min, std::max
    from = zero ? from : (from < mn ? mn : from);
    to = zero ? to : (mx < to ? mx : to);
  }
  return ok & (from <= to);
}

}  // namespace rehabopt::cable_robot::formulas
