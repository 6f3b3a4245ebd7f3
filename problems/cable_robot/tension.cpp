#include "problems/cable_robot/tension.hpp"

#include "problems/cable_robot/four_cable_math.hpp"

#include <Eigen/Dense>
#include <array>
#include <optional>
#include <stdexcept>

#include "problems/cable_robot/capacity_hyperplanes.hpp"

namespace rehabopt::cable_robot {
namespace {
using Status = TensionResult::Status;

// m = n + 1: T = T0 + lambda n with T0 = pinv(S) w orthogonal to the unit null vector n.
// The best margin over lambda, fixed-size and allocation-free (the hot path of workspaces).
struct NullSpaceMargin {
  bool singular = true;
  Eigen::Vector4d n, t0;
  double margin = -INFINITY, best_lambda = 0.0;
};

NullSpaceMargin Margin4(const CableRobotModel& model, const Eigen::Matrix<double, 3, 4>& s, const Eigen::Vector3d& w) {
  NullSpaceMargin r;
  const Eigen::Vector4d null = NullVector(s);
  if (null.norm() < 1e-12) return r;
  r.singular = false;
  r.n = null.normalized();
  r.t0 = s.transpose() * (s * s.transpose()).ldlt().solve(w);
  const Eigen::Vector4d& n = r.n;
  const Eigen::Vector4d& t0 = r.t0;
  // The lines of the margin: (t0_i - t_min_i) + n_i lambda and (t_max_i - t0_i) - n_i lambda.
  std::array<double, 8> a, b;
  for (int i = 0; i < 4; ++i) {
    a[2 * i] = t0[i] - model.t_lower[i], b[2 * i] = n[i];
    a[2 * i + 1] = model.t_upper[i] - t0[i], b[2 * i + 1] = -n[i];
  }
  auto margin_at = [&](double lambda) {
    double m = INFINITY;
    for (int k = 0; k < 8; ++k) m = std::min(m, a[k] + b[k] * lambda);
    return m;
  };
  // The concave margin peaks where a rising line meets a falling one.
  r.margin = margin_at(0.0);
  for (int k = 0; k < 8; ++k) {
    for (int j = 0; j < 8; ++j) {
      if (b[k] > 0 && b[j] < 0) {
        const double lambda = (a[j] - a[k]) / (b[k] - b[j]);
        if (const double m = margin_at(lambda); m > r.margin) r.margin = m, r.best_lambda = lambda;
      }
    }
  }
  return r;
}

double Tolerance(const CableRobotModel& model) { return 1e-12 * (1.0 + model.t_upper.maxCoeff()); }

bool Feasible4(const CableRobotModel& model, const NullSpaceMargin& m) {
  return !m.singular && m.margin >= -Tolerance(model);
}

// The lambda for which t0 + lambda n stays within the limits widened by the tolerance, as
// [lo, hi] (empty when lo > hi); nothing when a cable the null space does not move is out.
std::optional<std::array<double, 2>> LambdaInterval(const CableRobotModel& model, const Eigen::Vector4d& t0,
                                                    const Eigen::Vector4d& n) {
  const auto [lo_t, hi_t] = FeasibleTensionRange(model);
  std::array<double, 2> r{-INFINITY, INFINITY};
  for (int i = 0; i < 4; ++i) {
    if (n[i] == 0.0) {
      if (t0[i] < lo_t[i] || t0[i] > hi_t[i]) return std::nullopt;
      continue;
    }
    const double inv = 1.0 / n[i];
    const double l1 = (lo_t[i] - t0[i]) * inv, l2 = (hi_t[i] - t0[i]) * inv;
    r[0] = std::max(r[0], std::min(l1, l2));
    r[1] = std::min(r[1], std::max(l1, l2));
  }
  return r;
}

TensionResult OneDimensionalNullSpace(const CableRobotModel& model, const Eigen::Matrix<double, 3, 4>& s,
                                      const Eigen::Vector3d& w) {
  TensionResult r;
  const NullSpaceMargin m = Margin4(model, s, w);
  if (m.singular) {
    r.message = "the structure matrix has rank < 3 at this pose (singular)";
    return r;
  }
  const Eigen::Vector4d &n = m.n, &t0 = m.t0;
  const double best = m.margin, best_lambda = m.best_lambda;
  r.margin = best;
  if (!Feasible4(model, m)) {
    r.status = Status::kInfeasible;
    r.tensions = t0 + best_lambda * n;
    r.message = "no tensions within [t_min, t_max] balance the wrench (short by " + std::to_string(-best) + " N)";
    return r;
  }
  // Feasible interval of lambda; the minimum-norm tensions take the lambda nearest to 0.
  const auto interval = LambdaInterval(model, t0, n);
  const double lo = interval ? (*interval)[0] : 0.0, hi = interval ? (*interval)[1] : 0.0;
  r.status = Status::kFeasible;
  r.tensions = t0 + std::clamp(0.0, std::min(lo, hi), std::max(lo, hi)) * n;
  return r;
}

}  // namespace

Eigen::Vector4d NullVector(const Eigen::Matrix<double, 3, 4>& s) {
  Eigen::Vector4d n;
  formulas::NullVector(s.data(), n.data());
  return n;
}

TensionResult DistributeTensions(const CableRobotModel& model, const CableRobotData& data, const Eigen::Vector3d& w) {
  const int m = model.num_cables();
  if (m == 3) {  // exactly determined
    TensionResult r;
    const Eigen::Matrix3d s = data.structure.leftCols<3>();
    const Eigen::FullPivLU<Eigen::Matrix3d> lu(s);
    if (lu.rank() < 3) {
      r.message = "the structure matrix has rank < 3 at this pose (singular)";
      return r;
    }
    r.tensions = lu.solve(w);
    r.margin = std::min((r.tensions - model.t_lower).minCoeff(), (model.t_upper - r.tensions).minCoeff());
    r.status = r.margin >= 0 ? Status::kFeasible : Status::kInfeasible;
    if (!r.feasible()) r.message = "the unique tensions leave [t_min, t_max]";
    return r;
  }
  if (m == 4) return OneDimensionalNullSpace(model, data.structure.leftCols<4>(), w);
  return DistributeTensions(Eigen::MatrixXd(data.structure), w, model.t_lower, model.t_upper);
}

std::optional<double> SmallestTensionMargin(const CableRobotModel& model, const CableRobotData& data,
                                            const std::vector<Eigen::Vector3d>& wrenches) {
  double margin = INFINITY;
  if (model.num_cables() > 4) {
    const CapacityHyperplanes h = CapacityHyperplanesOf(data.structure, model.t_lower, model.t_upper);
    if (!h.full_rank) return std::nullopt;
    for (const Eigen::Vector3d& w : wrenches) margin = std::min(margin, TensionMargin(h, w));
    return margin;
  }
  for (const Eigen::Vector3d& w : wrenches) {
    const TensionResult t = DistributeTensions(model, data, w);
    if (t.status == TensionResult::Status::kSingular) return std::nullopt;
    margin = std::min(margin, t.margin);
  }
  return margin;
}

bool AllTensionsFeasible(const CableRobotModel& model, const CableRobotData& data,
                         const std::vector<Eigen::Vector3d>& wrenches) {
  if (model.num_cables() > 4) {
    const auto [lo, hi] = FeasibleTensionRange(model);
    const CapacityHyperplanes h = CapacityHyperplanesOf(data.structure, lo, hi);
    for (const Eigen::Vector3d& w : wrenches) {
      if (!(CapacityMargin(h, w) >= 0)) return false;
    }
    return true;
  }
  for (const Eigen::Vector3d& w : wrenches) {
    if (!TensionsFeasible(model, data, w)) return false;
  }
  return true;
}

bool TensionsFeasible(const CableRobotModel& model, const CableRobotData& data, const Eigen::Vector3d& w) {
  if (model.num_cables() > 4) return AllTensionsFeasible(model, data, {w});
  if (model.num_cables() != 4) return DistributeTensions(model, data, w).feasible();
  // margin >= -tol for some lambda  <=>  the lambda interval of the limits widened by tol is
  // not empty: an O(m) test instead of the margin's search. Any particular solution serves:
  // T = t0 + lambda n, with t0 from Cramer's rule on the best-conditioned 3 x 3 minor, whose
  // determinant is a component of the null vector already.
  const Eigen::Matrix<double, 3, 4> s = data.structure.leftCols<4>();
  double n[4];
  formulas::NullVector(s.data(), n);
  const auto [lo, hi] = FeasibleTensionRange(model);
  return formulas::Feasible(s.data(), n, w.data(), lo.data(), hi.data());
}

std::pair<Eigen::VectorXd, Eigen::VectorXd> FeasibleTensionRange(const CableRobotModel& model) {
  const double tol = Tolerance(model);
  return {model.t_lower.array() - tol, model.t_upper.array() + tol};
}

bool WrenchClosure(const CableRobotModel& model, const CableRobotData& data) {
  const int m = model.num_cables();
  if (m < 4) return false;  // positive spanning of R^3 needs n + 1 cables
  if (m == 4) {
    const Eigen::Matrix<double, 3, 4> s = data.structure.leftCols<4>();
    double n[4];
    formulas::NullVector(s.data(), n);
    return formulas::Closure(n);
  }
  // Scale-free: S T = 0 with every T_i in [1, 1000] exists iff a strictly positive null
  // vector does, short of those whose largest component exceeds 1000 times the smallest
  // (poses a hair's breadth from losing closure). Decided by the capacity hyperplanes of
  // those limits (no LP): the zero wrench is inside their zonotope.
  Eigen::JacobiSVD<Eigen::Matrix3Xd> svd(data.structure);
  if (svd.singularValues()[2] < 1e-12 * std::max(1.0, svd.singularValues()[0])) return false;  // rank < 3
  const CapacityHyperplanes h = CapacityHyperplanesOf(data.structure, 1.0, 1e3);
  return TensionMargin(h, Eigen::Vector3d::Zero()) >= -1e-9 * (1.0 + 1e3);
}

}  // namespace rehabopt::cable_robot
