#include "problems/cable_robot/spatial_cable_robot.hpp"

#include <Eigen/Dense>
#include <array>
#include <cmath>
#include <stdexcept>
#include <string>

#include "problems/cable_robot/cable_checks.hpp"

namespace rehabopt::cable_robot {

SpatialCableRobot SpatialCableRobot::Make(Eigen::Matrix3Xd anchors, Eigen::Matrix3Xd attachments, double t_min,
                                          double t_max) {
  const int m = static_cast<int>(anchors.cols());
  if (m < kMinCables || m > kMaxCables) {
    throw std::invalid_argument("a spatial cable robot needs " + std::to_string(kMinCables) + " to " +
                                std::to_string(kMaxCables) + " cables, got " + std::to_string(m) +
                                " (6 DOF need at least 7 cables pulling for full constraint; a platform held by "
                                "fewer under gravity is not modelled)");
  }
  if (attachments.cols() != m) {
    throw std::invalid_argument(std::to_string(m) + " anchors but " + std::to_string(attachments.cols()) +
                                " attachments");
  }
  CheckCablePoints(anchors, attachments, t_min, t_max);
  const Eigen::Matrix3Xd spread = anchors.colwise() - anchors.col(0);
  if (Eigen::FullPivLU<Eigen::Matrix3Xd>(spread).rank() < 3) {
    throw std::invalid_argument("the anchors lie in one plane: no frame around the platform can pull it both ways "
                                "across that plane");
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
  return list;
}

SpatialCableRobot SpatialRobotFrom(int cables, std::span<const double> p) {
  CheckParameterCount(p, 6 * static_cast<std::size_t>(cables) + 2, "cable_robot.spatial");
  Eigen::Matrix3Xd anchors(3, cables), attachments(3, cables);
  for (int i = 0; i < cables; ++i) {
    anchors.col(i) << p[6 * i], p[6 * i + 1], p[6 * i + 2];
    attachments.col(i) << p[6 * i + 3], p[6 * i + 4], p[6 * i + 5];
  }
  return SpatialCableRobot::Make(std::move(anchors), std::move(attachments), p[6 * cables], p[6 * cables + 1]);
}

Eigen::Matrix3d RollPitchYaw(double roll, double pitch, double yaw) {
  return (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

SpatialCableData::SpatialCableData(const SpatialCableRobot& robot)
    : r(3, robot.num_cables()), u(3, robot.num_cables()), length(robot.num_cables()), structure(6, robot.num_cables()) {}

bool InverseKinematics(const SpatialCableRobot& robot, SpatialCableData& d, const Eigen::Vector3d& position,
                       const Eigen::Matrix3d& rotation) {
  d.r.noalias() = rotation * robot.attachments;
  bool ok = true;
  for (int i = 0; i < robot.num_cables(); ++i) {
    const Eigen::Vector3d cable = robot.anchors.col(i) - position - d.r.col(i);
    d.length[i] = cable.norm();
    ok &= d.length[i] > 1e-12;
    d.u.col(i) = cable / d.length[i];
    d.structure.col(i) << d.u.col(i), d.r.col(i).cross(d.u.col(i));
  }
  return ok;
}

Eigen::VectorXd CableSpeeds(const SpatialCableData& d, const Eigen::Vector3d& v, const Eigen::Vector3d& omega) {
  Eigen::Matrix<double, 6, 1> twist;
  twist << v, omega;
  return -(d.structure.transpose() * twist);
}

namespace {

// WrenchBoxFeasible for M cables, every size fixed at compile time (no allocation, unrolled).
//
// With S' = Q1 R (QR of the m x 6 transpose), S+ = Q1 R^-T gives the tensions S+ w that
// balance w with least norm, and the null space of S, spanned by the columns of some N, gives
// all others: S+ w + N lambda. Some lie within the limits iff (Farkas)
//   |y.(S+ w - t_mid)| <= (t_max - t_min) / 2 |y|_1   for every y in the row space of S,
// and it suffices to check the y of smallest support, the circuits: a y in the row space
// is orthogonal to N, so on any m - 5 cables J it is the generalised cross product of the
// rows N_J (the cofactors of the (m - 6) x (m - 6) minors); C(m, m - 5) = C(m, 5) subsets,
// one per capacity hyperplane of capacity_hyperplanes.hpp, at a 2 x 2 determinant each for
// m = 8 instead of a 5 x 6 null space. Subsets whose rows are dependent give y = 0 and are
// skipped: their circuits are smaller and appear in other subsets. Over the box centre +-
// half the left side is largest at |y.a| + sum_k |y.(S+ e_k)| half_k, a = S+ (centre - S t_mid).
template <int M>
bool WrenchBoxFeasibleOf(const SpatialCableRobot& robot, const SpatialCableData& d, const Wrench6& centre,
                         const Wrench6& half) {
  constexpr int kNull = M - 6;
  const double mid = 0.5 * (robot.t_min + robot.t_max), half_range = 0.5 * (robot.t_max - robot.t_min);
  const double reach = half_range + 1e-12 * (1.0 + robot.t_max);
  // Q1 R = S' by modified Gram-Schmidt (Q1 orthonormal to round-off times S's condition
  // number). Eigen's HouseholderQR is exact too, but its blocked code costs 4x at this size.
  Eigen::Matrix<double, M, 6> q = d.structure.transpose();
  Eigen::Matrix<double, 6, 6> r = Eigen::Matrix<double, 6, 6>::Zero();
  for (int j = 0; j < 6; ++j) {
    const double length = q.col(j).norm();
    for (int i = 0; i < j; ++i) {
      r(i, j) = q.col(i).dot(q.col(j));
      q.col(j) -= r(i, j) * q.col(i);
    }
    r(j, j) = q.col(j).norm();
    if (!(r(j, j) > 1e-10 * length)) return false;  // S lacks rank 6: no box of wrenches is feasible
    q.col(j) /= r(j, j);
  }
  // Row i of `box`: a_i, then the half-widths' reach on cable i, (S+)_ik half_k, with
  // S+ = Q1 R^-T: forward substitution with R' on all columns at once, then Q1.
  Eigen::Matrix<double, 6, 7, Eigen::RowMajor> x;
  x.col(0) = centre - mid * d.structure.rowwise().sum();
  x.template rightCols<6>() = half.cwiseAbs().asDiagonal();
  for (int i = 0; i < 6; ++i) {
    for (int k = 0; k < i; ++k) x.row(i) -= r(k, i) * x.row(k);
    x.row(i) /= r(i, i);
  }
  Eigen::Matrix<double, M, 7, Eigen::RowMajor> box;
  for (int i = 0; i < M; ++i) {
    box.row(i) = q(i, 0) * x.row(0);
    for (int k = 1; k < 6; ++k) box.row(i) += q(i, k) * x.row(k);
  }
  // Sufficient first, and cheap: S+ w itself within the limits over the whole box.
  if ((box.cwiseAbs().rowwise().sum().array() <= reach).all()) return true;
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
  std::array<int, kNull + 1> pick;
  for (int k = 0; k <= kNull; ++k) pick[k] = k;
  while (true) {
    Eigen::Matrix<double, kNull + 1, 1> y;
    if constexpr (kNull == 1) {
      y << null(pick[1], 0), -null(pick[0], 0);
    } else if constexpr (kNull == 2) {
      const auto cross = [&](int a, int b) { return null(a, 0) * null(b, 1) - null(a, 1) * null(b, 0); };
      y << cross(pick[1], pick[2]), -cross(pick[0], pick[2]), cross(pick[0], pick[1]);
    } else {
      for (int j = 0; j <= kNull; ++j) {
        Eigen::Matrix<double, kNull, kNull> minor;
        for (int k = 0, row = 0; k <= kNull; ++k) {
          if (k != j) minor.row(row++) = null.row(pick[k]);
        }
        y[j] = (j % 2 ? -1.0 : 1.0) * minor.determinant();
      }
    }
    const double norm = y.cwiseAbs().sum();
    if (norm > 1e-12) {
      Eigen::Matrix<double, 1, 7> along = y[0] * box.row(pick[0]);
      for (int j = 1; j <= kNull; ++j) along += y[j] * box.row(pick[j]);
      if (along.cwiseAbs().sum() > reach * norm) return false;
    }
    // The next (m - 5)-subset of the m cables, in lexicographic order.
    int k = kNull;
    while (k >= 0 && pick[k] == M - 1 - kNull + k) --k;
    if (k < 0) return true;
    ++pick[k];
    for (int j = k + 1; j <= kNull; ++j) pick[j] = pick[j - 1] + 1;
  }
}

}  // namespace

bool WrenchBoxFeasible(const SpatialCableRobot& robot, const SpatialCableData& d, const Wrench6& centre,
                       const Wrench6& half) {
  static_assert(SpatialCableRobot::kMinCables == 7 && SpatialCableRobot::kMaxCables == 12);
  switch (robot.num_cables()) {
    case 7: return WrenchBoxFeasibleOf<7>(robot, d, centre, half);
    case 8: return WrenchBoxFeasibleOf<8>(robot, d, centre, half);
    case 9: return WrenchBoxFeasibleOf<9>(robot, d, centre, half);
    case 10: return WrenchBoxFeasibleOf<10>(robot, d, centre, half);
    case 11: return WrenchBoxFeasibleOf<11>(robot, d, centre, half);
    case 12: return WrenchBoxFeasibleOf<12>(robot, d, centre, half);
  }
  throw std::logic_error("WrenchBoxFeasible: " + std::to_string(robot.num_cables()) + " cables");
}

}  // namespace rehabopt::cable_robot
