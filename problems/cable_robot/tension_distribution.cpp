#include "problems/cable_robot/tension_distribution.hpp"

#include <Eigen/SVD>
#include <algorithm>

#include "problems/cable_robot/tension_lp.hpp"
#include "problems/cable_robot/tension_qp.hpp"

namespace rehabopt::cable_robot {

TensionResult DistributeTensions(const Eigen::MatrixXd& s, const Eigen::VectorXd& w, const Eigen::VectorXd& t_min,
                                 const Eigen::VectorXd& t_max) {
  using Status = TensionResult::Status;
  TensionResult r;
  const Eigen::Index n = s.rows();
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(s);
  if (s.cols() < n || svd.singularValues()[n - 1] < 1e-12 * std::max(1.0, svd.singularValues()[0])) {
    r.message = "the structure matrix has rank < " + std::to_string(n) + " at this pose (singular)";
    return r;
  }
  const MarginLpResult margin = SolveMarginLp(s, w, t_min, t_max);
  if (!margin.solved) {
    r.status = Status::kInfeasible;
    r.message = "the margin LP did not solve (" + margin.message + ")";
    return r;
  }
  r.margin = margin.margin;
  if (r.margin < -1e-9 * (1.0 + t_max.maxCoeff())) {
    r.status = Status::kInfeasible;
    r.tensions = margin.tensions;
    r.message = "no tensions within [t_min, t_max] balance the wrench (short by " + std::to_string(-r.margin) + " N)";
    return r;
  }
  const MinimumNormResult t = MinimumNormTensions(s, w, t_min, t_max, margin.tensions);
  if (!t.solved) {
    r.status = Status::kInfeasible;
    r.message = "the tension QP did not solve (" + t.message + ")";
    return r;
  }
  r.status = Status::kFeasible;
  r.tensions = t.tensions;
  return r;
}

}  // namespace rehabopt::cable_robot
