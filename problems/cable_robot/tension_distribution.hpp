#pragma once
// Tension distribution of any cable robot, planar or spatial: for a structure matrix S
// (n x m, m >= n) and a wrench w, the margin by an LP (tension_lp.hpp, GLPK) and the
// minimum-norm tensions within each cable's limits by an exact active-set QP (tension_qp.hpp)
// from the LP's tensions. Both are safe from many threads at once.
#include <Eigen/Core>
#include <cmath>
#include <string>

namespace rehabopt::cable_robot {

struct TensionResult {
  enum class Status { kFeasible, kInfeasible, kSingular };
  Status status = Status::kSingular;
  Eigen::VectorXd tensions;  // N; the minimum-norm tensions within the limits when feasible
  // The largest achievable min_i min(T_i - t_min, t_max - T_i): how far the best tensions
  // stay from both limits. Negative: no tensions within the limits balance w.
  double margin = -INFINITY;
  std::string message;

  bool feasible() const { return status == Status::kFeasible; }
};

// Each cable i within [t_min_i, t_max_i].
TensionResult DistributeTensions(const Eigen::MatrixXd& structure, const Eigen::VectorXd& wrench,
                                 const Eigen::VectorXd& t_min, const Eigen::VectorXd& t_max);
// With the same limits for every cable.
inline TensionResult DistributeTensions(const Eigen::MatrixXd& structure, const Eigen::VectorXd& wrench, double t_min,
                                        double t_max) {
  const Eigen::Index m = structure.cols();
  return DistributeTensions(structure, wrench, Eigen::VectorXd::Constant(m, t_min), Eigen::VectorXd::Constant(m, t_max));
}

}  // namespace rehabopt::cable_robot
