#include "problems/cable_robot/spatial_cable_robot.hpp"

#include <Eigen/Dense>
#include <array>
#include <cmath>
#include <stdexcept>
#include <string>

#include "problems/cable_robot/cable_checks.hpp"
#include "problems/common/avx2_clone.hpp"
#include "problems/common/fast_sincos.hpp"

namespace rehabopt::cable_robot {

SpatialCableRobot SpatialCableRobot::Make(Eigen::Matrix3Xd anchors, Eigen::Matrix3Xd attachments, double t_min,
                                          double t_max, Suspension suspension, Eigen::VectorXd t_lower,
                                          Eigen::VectorXd t_upper) {
  const int m = static_cast<int>(anchors.cols());
  const bool suspended = suspension == Suspension::kSuspended;
  const int least = suspended ? kMinSuspendedCables : kMinCables;
  if (m < least || m > kMaxCables) {
    throw std::invalid_argument(
        std::string(suspended ? "a suspended" : "a fully constrained") + " spatial cable robot needs " +
        std::to_string(least) + " to " + std::to_string(kMaxCables) + " cables, got " + std::to_string(m) +
        (suspended ? " (with fewer than 6 the cables do not fix the pose: gravity's equilibrium would, which is not "
                     "modelled)"
                   : " (6 DOF need at least 7 cables pulling for full constraint; a platform that gravity holds "
                     "on 6 is the kind cable_robot.spatial_suspended)"));
  }
  if (attachments.cols() != m) {
    throw std::invalid_argument(std::to_string(m) + " anchors but " + std::to_string(attachments.cols()) +
                                " attachments");
  }
  CheckCablePoints(anchors, attachments);
  CableTensionLimits(m, t_min, t_max, t_lower, t_upper);
  const Eigen::Matrix3Xd spread = anchors.colwise() - anchors.col(0);
  if (!suspended && Eigen::FullPivLU<Eigen::Matrix3Xd>(spread).rank() < 3) {
    throw std::invalid_argument("the anchors lie in one plane: no frame around the platform can pull it both ways "
                                "across that plane (a robot that gravity holds under a ceiling is the kind "
                                "cable_robot.spatial_suspended)");
  }
  // Attachments on one line leave the platform free to turn about it at every pose (S has
  // rank 5 or less everywhere).
  if (Eigen::FullPivLU<Eigen::Matrix3Xd>(attachments.colwise() - attachments.col(0)).rank() < 2) {
    throw std::invalid_argument("the attachments lie on one line: the cables cannot turn the platform about it at any "
                                "pose (the structure matrix has rank 5 or less everywhere)");
  }
  SpatialCableRobot robot;
  robot.anchors = std::move(anchors);
  robot.attachments = std::move(attachments);
  robot.t_min = t_min;
  robot.t_max = t_max;
  robot.t_lower = std::move(t_lower);
  robot.t_upper = std::move(t_upper);
  return robot;
}

std::vector<ParameterSpec> SpatialParameters(int cables) {
  // A frame of up to 10 m either way; attachments within 2 m of the platform's reference point.
  std::vector<ParameterSpec> list;
  for (int i = 1; i <= cables; ++i) {
    const std::string n = std::to_string(i);
    for (const char* axis : {"x", "y", "z"}) {
      list.push_back({"anchor_" + n + "_" + axis, Quantity::kLength, -10.0, 10.0,
                      "frame anchor of cable " + n + ", " + axis + " (frame coordinates)"});
    }
    for (const char* axis : {"x", "y", "z"}) {
      list.push_back({"attachment_" + n + "_" + axis, Quantity::kLength, -2.0, 2.0,
                      "platform attachment of cable " + n + ", " + axis + " (platform coordinates)"});
    }
  }
  list.push_back({"t_min", Quantity::kForce, 0.0, 1e5, "smallest allowed cable tension"});
  list.push_back({"t_max", Quantity::kForce, 0.0, 1e5, "largest allowed cable tension"});
  AppendCableTensionLimits(cables, list);
  return list;
}

SpatialCableRobot SpatialRobotFrom(const SpatialShape& shape, std::span<const double> p) {
  const int cables = shape.cables;
  CheckParameterCount(p, 8 * static_cast<std::size_t>(cables) + 2, "cable_robot.spatial");
  Eigen::Matrix3Xd anchors(3, cables), attachments(3, cables);
  Eigen::VectorXd lower(cables), upper(cables);
  for (int i = 0; i < cables; ++i) {
    anchors.col(i) << p[6 * i], p[6 * i + 1], p[6 * i + 2];
    attachments.col(i) << p[6 * i + 3], p[6 * i + 4], p[6 * i + 5];
    lower[i] = p[6 * cables + 2 + 2 * i], upper[i] = p[6 * cables + 3 + 2 * i];
  }
  return SpatialCableRobot::Make(std::move(anchors), std::move(attachments), p[6 * cables], p[6 * cables + 1],
                                 shape.suspension, std::move(lower), std::move(upper));
}

namespace {
constexpr int kLanes = SpatialLanes::kLanes;
constexpr int kMax = SpatialCableRobot::kMaxCables;

// The arithmetic the one-pose functions and SpatialLanes share, written once on plain
// doubles so that a loop over poses compiles to vector instructions with the same results.

// R = Rz(yaw) Ry(pitch) Rx(roll), row-major.
inline void Rotation(double roll, double pitch, double yaw, double* r) {
  double sr, cr, sp, cp, sy, cy;
  FastSinCos(roll, sr, cr);
  FastSinCos(pitch, sp, cp);
  FastSinCos(yaw, sy, cy);
  r[0] = cy * cp, r[1] = cy * sp * sr - sy * cr, r[2] = cy * sp * cr + sy * sr;
  r[3] = sy * cp, r[4] = sy * sp * sr + cy * cr, r[5] = sy * sp * cr - cy * sr;
  r[6] = -sp, r[7] = cp * sr, r[8] = cp * cr;
}

// Cable i at pose (p, R): r = R b, its length, and its column [u; r x u] of S. False for a
// cable of zero length.
inline bool Cable(const double* rot, const double* p, const double* a, const double* b, double* r, double& length,
                  double* column) {
  double cable[3];
  for (int k = 0; k < 3; ++k) {
    r[k] = rot[3 * k] * b[0] + rot[3 * k + 1] * b[1] + rot[3 * k + 2] * b[2];
    cable[k] = a[k] - p[k] - r[k];
  }
  length = std::sqrt(cable[0] * cable[0] + cable[1] * cable[1] + cable[2] * cable[2]);
  const double inverse = 1.0 / length;
  for (int k = 0; k < 3; ++k) column[k] = cable[k] * inverse;
  column[3] = r[1] * column[2] - r[2] * column[1];
  column[4] = r[2] * column[0] - r[0] * column[2];
  column[5] = r[0] * column[1] - r[1] * column[0];
  return length > 1e-12;
}

// Per lane: S' = Q1 R by modified Gram-Schmidt, and `box` (row i: a_i, then (S+)_ik half_k;
// S+ = Q1 R^-T, a = S+ (centre - S t_mid)); `sufficient` when S+ w stays within the limits
// over the whole box, `full_rank` unless a column of S' is dependent on those before it.
struct Factor {
  double q[6][kMax][kLanes];
  double box[kMax][7][kLanes];
  bool full_rank[kLanes], sufficient[kLanes];
};

REHABOPT_AVX2_CLONE
void FactorLanes(int m, const double (&s)[6][kMax][kLanes], const double* centre, const double* half, const double* mid,
                 const double* reach, Factor& f) {
  double r[6][6][kLanes], rank[kLanes];
  for (int l = 0; l < kLanes; ++l) rank[l] = 1;
  for (int j = 0; j < 6; ++j) {
    for (int i = 0; i < m; ++i) {
      for (int l = 0; l < kLanes; ++l) f.q[j][i][l] = s[j][i][l];
    }
  }
  for (int j = 0; j < 6; ++j) {
    double length[kLanes] = {}, norm[kLanes] = {}, inverse[kLanes];
    for (int i = 0; i < m; ++i) {
      for (int l = 0; l < kLanes; ++l) length[l] += f.q[j][i][l] * f.q[j][i][l];
    }
    for (int k = 0; k < j; ++k) {
      double dot[kLanes] = {};
      for (int i = 0; i < m; ++i) {
        for (int l = 0; l < kLanes; ++l) dot[l] += f.q[k][i][l] * f.q[j][i][l];
      }
      for (int i = 0; i < m; ++i) {
        for (int l = 0; l < kLanes; ++l) f.q[j][i][l] -= dot[l] * f.q[k][i][l];
      }
      for (int l = 0; l < kLanes; ++l) r[k][j][l] = dot[l];
    }
    for (int i = 0; i < m; ++i) {
      for (int l = 0; l < kLanes; ++l) norm[l] += f.q[j][i][l] * f.q[j][i][l];
    }
    for (int l = 0; l < kLanes; ++l) {
      const double n = std::sqrt(norm[l]);
      const bool independent = n > 1e-10 * std::sqrt(length[l]);
      rank[l] = independent ? rank[l] : 0.0;
      r[j][j][l] = independent ? n : 1.0;  // 1: the lane's result is void, keep it finite
      inverse[l] = 1.0 / r[j][j][l];
    }
    for (int i = 0; i < m; ++i) {
      for (int l = 0; l < kLanes; ++l) f.q[j][i][l] *= inverse[l];
    }
  }
  // x = R^-T [centre - S t_mid, diag |half|] by forward substitution; box = Q1 x.
  double x[6][7][kLanes];
  for (int k = 0; k < 6; ++k) {
    for (int l = 0; l < kLanes; ++l) {
      double sum = 0;
      for (int i = 0; i < m; ++i) sum += s[k][i][l] * mid[i];
      x[k][0][l] = centre[k] - sum;
    }
    for (int c = 0; c < 6; ++c) {
      for (int l = 0; l < kLanes; ++l) x[k][1 + c][l] = c == k ? std::abs(half[c]) : 0.0;
    }
  }
  for (int i = 0; i < 6; ++i) {
    for (int k = 0; k < i; ++k) {
      for (int c = 0; c < 7; ++c) {
        for (int l = 0; l < kLanes; ++l) x[i][c][l] -= r[k][i][l] * x[k][c][l];
      }
    }
    for (int c = 0; c < 7; ++c) {
      for (int l = 0; l < kLanes; ++l) x[i][c][l] /= r[i][i][l];
    }
  }
  double worst[kLanes];  // the largest excess of a cable's reach over its half-range
  for (int l = 0; l < kLanes; ++l) worst[l] = -INFINITY;
  for (int i = 0; i < m; ++i) {
    double row[kLanes] = {};
    for (int c = 0; c < 7; ++c) {
      for (int l = 0; l < kLanes; ++l) {
        double b = 0;
        for (int k = 0; k < 6; ++k) b += f.q[k][i][l] * x[k][c][l];
        f.box[i][c][l] = b;
        row[l] += std::abs(b);
      }
    }
    for (int l = 0; l < kLanes; ++l) worst[l] = std::max(worst[l], row[l] - reach[i]);
  }
  for (int l = 0; l < kLanes; ++l) f.full_rank[l] = rank[l] != 0, f.sufficient[l] = rank[l] != 0 && worst[l] <= 0;
}

// The exact test at one lane that the sufficient test left open (full rank), for M cables.
//
// With S' = Q1 R, S+ = Q1 R^-T gives the tensions S+ w that balance w with least norm, and
// the null space of S, spanned by the columns of some N, gives all others: S+ w + N lambda.
// Some lie within the limits iff (Farkas)
//   |y.(S+ w - t_mid)| <= sum_i |y_i| (t_max_i - t_min_i) / 2   for every y in the row space of S,
// and it suffices to check the y of smallest support, the circuits: a y in the row space
// is orthogonal to N, so on any m - 5 cables J it is the generalised cross product of the
// rows N_J (the cofactors of the (m - 6) x (m - 6) minors); C(m, m - 5) = C(m, 5) subsets,
// one per capacity hyperplane of capacity_hyperplanes.hpp, at a 2 x 2 determinant each for
// m = 8 instead of a 5 x 6 null space. Subsets whose rows are dependent give y = 0 and are
// skipped: their circuits are smaller and appear in other subsets. Over the box centre +-
// half the left side is largest at |y.a| + sum_k |y.(S+ e_k)| half_k.
template <int M>
[[gnu::always_inline]] inline bool CircuitsHold(const Factor& f, int lane, const double* reach) {
  constexpr int kNull = M - 6;
  Eigen::Matrix<double, M, 6> q;
  Eigen::Matrix<double, M, 7, Eigen::RowMajor> box;
  for (int i = 0; i < M; ++i) {
    for (int k = 0; k < 6; ++k) q(i, k) = f.q[k][i][lane];
    for (int c = 0; c < 7; ++c) box(i, c) = f.box[i][c][lane];
  }
  // An orthonormal basis of the null space from the projector I - Q1 Q1', by pivoted
  // Cholesky (its eigenvalues are 0 and 1, so its pivots are far from round-off).
  Eigen::Matrix<double, M, M> projector = Eigen::Matrix<double, M, M>::Identity() - q.lazyProduct(q.transpose());
  Eigen::Matrix<double, M, kNull> null;
  for (int k = 0; k < kNull; ++k) {
    int j;
    if (!(projector.diagonal().maxCoeff(&j) > 0.5 / M)) return false;  // rank 6 was checked: unreachable
    null.col(k) = projector.col(j) / std::sqrt(projector(j, j));
    projector -= null.col(k).lazyProduct(null.col(k).transpose());
  }
  // Whether the circuit y on cables `pick` holds (each cable's half-range weighs its |y_j|).
  const auto holds = [&](const auto& pick, const auto& y) {
    const double norm = y.cwiseAbs().sum();
    if (!(norm > 1e-12)) return true;
    Eigen::Matrix<double, 1, 7> along = y[0] * box.row(pick[0]);
    double bound = std::abs(y[0]) * reach[pick[0]];
    for (int j = 1; j <= kNull; ++j) along += y[j] * box.row(pick[j]), bound += std::abs(y[j]) * reach[pick[j]];
    return along.cwiseAbs().sum() <= bound;
  };
  if constexpr (kNull == 2) {
    // 8 cables, the common case: the 2 x 2 determinants of every pair of rows once, then the
    // triples in three plain loops.
    double cross[M][M];
    for (int a = 0; a < M; ++a) {
      for (int b = a + 1; b < M; ++b) cross[a][b] = null(a, 0) * null(b, 1) - null(a, 1) * null(b, 0);
    }
    for (int i = 0; i < M; ++i) {
      for (int j = i + 1; j < M; ++j) {
        for (int k = j + 1; k < M; ++k) {
          if (!holds(std::array{i, j, k}, Eigen::Vector3d(cross[j][k], -cross[i][k], cross[i][j]))) return false;
        }
      }
    }
    return true;
  }
  std::array<int, kNull + 1> pick;
  for (int k = 0; k <= kNull; ++k) pick[k] = k;
  while (true) {
    Eigen::Matrix<double, kNull + 1, 1> y;
    if constexpr (kNull == 1) {
      y << null(pick[1], 0), -null(pick[0], 0);
    } else {
      for (int j = 0; j <= kNull; ++j) {
        Eigen::Matrix<double, kNull, kNull> minor;
        for (int k = 0, row = 0; k <= kNull; ++k) {
          if (k != j) minor.row(row++) = null.row(pick[k]);
        }
        y[j] = (j % 2 ? -1.0 : 1.0) * minor.determinant();
      }
    }
    if (!holds(pick, y)) return false;
    // The next (m - 5)-subset of the m cables, in lexicographic order.
    int k = kNull;
    while (k >= 0 && pick[k] == M - 1 - kNull + k) --k;
    if (k < 0) return true;
    ++pick[k];
    for (int j = k + 1; j <= kNull; ++j) pick[j] = pick[j - 1] + 1;
  }
}

// CircuitsHold for the robot's cable count (inlined here, so that it has an AVX2 copy too).
REHABOPT_AVX2_CLONE
bool CircuitsHoldFor(int m, const Factor& f, int lane, const double* reach) {
  static_assert(SpatialCableRobot::kMinSuspendedCables == 6 && SpatialCableRobot::kMaxCables == 12);
  switch (m) {
    case 6: return false;  // S is square: its tensions S^-1 w are the only ones, the sufficient test was exact
    case 7: return CircuitsHold<7>(f, lane, reach);
    case 8: return CircuitsHold<8>(f, lane, reach);
    case 9: return CircuitsHold<9>(f, lane, reach);
    case 10: return CircuitsHold<10>(f, lane, reach);
    case 11: return CircuitsHold<11>(f, lane, reach);
    case 12: return CircuitsHold<12>(f, lane, reach);
  }
  throw std::logic_error("WrenchBoxFeasible: " + std::to_string(m) + " cables");
}

// The verdicts of the lanes whose structure matrices `s` holds (the first `count`).
void BoxVerdicts(const SpatialCableRobot& robot, const double (&s)[6][kMax][kLanes], int count, const Wrench6& centre,
                 const Wrench6& half, bool* feasible) {
  // Each cable's middle and half-range, widened by the tolerance.
  double mid[kMax], reach[kMax];
  const double tol = 1e-12 * (1.0 + robot.t_upper.maxCoeff());
  for (int i = 0; i < robot.num_cables(); ++i) {
    mid[i] = 0.5 * (robot.t_lower[i] + robot.t_upper[i]), reach[i] = 0.5 * (robot.t_upper[i] - robot.t_lower[i]) + tol;
  }
  Factor f;
  FactorLanes(robot.num_cables(), s, centre.data(), half.data(), mid, reach, f);
  for (int l = 0; l < count; ++l) {
    if (!f.full_rank[l] || f.sufficient[l]) {
      feasible[l] = f.sufficient[l];  // S lacks rank 6: no box of wrenches is feasible
      continue;
    }
    feasible[l] = CircuitsHoldFor(robot.num_cables(), f, l, reach);
  }
}

}  // namespace

Eigen::Matrix3d RollPitchYaw(double roll, double pitch, double yaw) {
  double r[9];
  Rotation(roll, pitch, yaw, r);
  Eigen::Matrix3d m;
  m << r[0], r[1], r[2], r[3], r[4], r[5], r[6], r[7], r[8];
  return m;
}

SpatialCableData::SpatialCableData(const SpatialCableRobot& robot)
    : r(3, robot.num_cables()), u(3, robot.num_cables()), length(robot.num_cables()), structure(6, robot.num_cables()) {}

bool InverseKinematics(const SpatialCableRobot& robot, SpatialCableData& d, const Eigen::Vector3d& position,
                       const Eigen::Matrix3d& rotation) {
  const Eigen::Matrix<double, 3, 3, Eigen::RowMajor> rot = rotation;
  bool ok = true;
  for (int i = 0; i < robot.num_cables(); ++i) {
    ok &= Cable(rot.data(), position.data(), robot.anchors.col(i).data(), robot.attachments.col(i).data(),
                d.r.col(i).data(), d.length[i], d.structure.col(i).data());
    d.u.col(i) = d.structure.col(i).head<3>();
  }
  return ok;
}

Eigen::VectorXd CableSpeeds(const SpatialCableData& d, const Eigen::Vector3d& v, const Eigen::Vector3d& omega) {
  Eigen::Matrix<double, 6, 1> twist;
  twist << v, omega;
  return -(d.structure.transpose() * twist);
}

Eigen::VectorXd CableAccelerations(const SpatialCableData& d, const Eigen::Vector3d& v, const Eigen::Vector3d& omega,
                                   const Eigen::Vector3d& a, const Eigen::Vector3d& alpha) {
  Eigen::VectorXd out(d.length.size());
  for (Eigen::Index i = 0; i < out.size(); ++i) {
    const Eigen::Vector3d r = d.r.col(i), u = d.u.col(i);
    const Eigen::Vector3d p1 = v + omega.cross(r), p2 = a + alpha.cross(r) + omega.cross(omega.cross(r));
    const double l1 = -u.dot(p1);
    out[i] = -u.dot(p2) + (p1.squaredNorm() - l1 * l1) / d.length[i];
  }
  return out;
}

bool WrenchBoxFeasible(const SpatialCableRobot& robot, const SpatialCableData& d, const Wrench6& centre,
                       const Wrench6& half) {
  double s[6][kMax][kLanes];  // every lane the same matrix: the other lanes' results go unused
  for (int k = 0; k < 6; ++k) {
    for (int i = 0; i < robot.num_cables(); ++i) {
      for (int l = 0; l < kLanes; ++l) s[k][i][l] = d.structure(k, i);
    }
  }
  bool feasible;
  BoxVerdicts(robot, s, 1, centre, half, &feasible);
  return feasible;
}

SpatialLanes::SpatialLanes(const SpatialCableRobot& robot, const Wrench6& centre, const Wrench6& half)
    : robot_(robot), centre_(centre), half_(half) {}

REHABOPT_AVX2_CLONE
void SpatialLanes::Test(const Poses& pose, int count, std::array<bool, kLanes>& feasible) const {
  const int m = robot_.num_cables();
  double a[3][kMax], b[3][kMax];  // local copies: the outputs cannot alias them, so the loops vectorise
  for (int i = 0; i < m; ++i) {
    for (int k = 0; k < 3; ++k) a[k][i] = robot_.anchors(k, i), b[k][i] = robot_.attachments(k, i);
  }
  double rot[9][kLanes], s[6][kMax][kLanes];
  bool placed[kLanes];
  for (int l = 0; l < kLanes; ++l) {
    double r[9];
    Rotation(pose[3][l], pose[4][l], pose[5][l], r);
    for (int k = 0; k < 9; ++k) rot[k][l] = r[k];
    placed[l] = true;
  }
  for (int i = 0; i < m; ++i) {
    const double ai[3] = {a[0][i], a[1][i], a[2][i]}, bi[3] = {b[0][i], b[1][i], b[2][i]};
    for (int l = 0; l < kLanes; ++l) {
      double rl[9], r[3], length, column[6];
      for (int k = 0; k < 9; ++k) rl[k] = rot[k][l];
      const double p[3] = {pose[0][l], pose[1][l], pose[2][l]};
      placed[l] &= Cable(rl, p, ai, bi, r, length, column);
      for (int k = 0; k < 6; ++k) s[k][i][l] = column[k];
    }
  }
  bool box[kLanes];
  BoxVerdicts(robot_, s, count, centre_, half_, box);
  for (int l = 0; l < count; ++l) feasible[l] = placed[l] && box[l];
}

}  // namespace rehabopt::cable_robot
