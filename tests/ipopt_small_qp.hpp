#pragma once
// A small dense QP or LP solved with Ipopt: the independent method the tests check the
// tension LP (GLPK) and QP (active set) against:
//   min 1/2 x' diag(h) x + c' x  s.t.  cl <= C x <= cu,  xl <= x <= xu.
#include <Eigen/Core>
#include <string>

namespace rehabopt::cable_robot {

struct SmallQp {
  Eigen::VectorXd h, c;        // n
  Eigen::MatrixXd C;           // k x n
  Eigen::VectorXd cl, cu;      // k (equal for equalities)
  Eigen::VectorXd xl, xu;      // n
  Eigen::VectorXd x0;          // n, start point
};

struct SmallQpResult {
  bool solved = false;      // Ipopt converged to an optimum
  bool infeasible = false;  // Ipopt proved the constraints inconsistent
  Eigen::VectorXd x;
  std::string message;
};

SmallQpResult SolveSmallQp(const SmallQp& qp);

// The tension problems of a structure matrix S (n x m) and wrench w, as Ipopt takes them:
// the margin LP (x = [T; s]: max s, S T = w, t_min_i + s <= T_i <= t_max_i - s) and the
// minimum-norm QP (min |T|^2, S T = w, t_min_i <= T_i <= t_max_i) from `start`; each cable's
// limits, or common ones.
SmallQp TensionMarginLp(const Eigen::MatrixXd& s, const Eigen::VectorXd& w, const Eigen::VectorXd& t_min,
                        const Eigen::VectorXd& t_max);
SmallQp MinimumNormQp(const Eigen::MatrixXd& s, const Eigen::VectorXd& w, const Eigen::VectorXd& t_min,
                      const Eigen::VectorXd& t_max, const Eigen::VectorXd& start);
inline SmallQp TensionMarginLp(const Eigen::MatrixXd& s, const Eigen::VectorXd& w, double t_min, double t_max) {
  return TensionMarginLp(s, w, Eigen::VectorXd::Constant(s.cols(), t_min), Eigen::VectorXd::Constant(s.cols(), t_max));
}
inline SmallQp MinimumNormQp(const Eigen::MatrixXd& s, const Eigen::VectorXd& w, double t_min, double t_max,
                             const Eigen::VectorXd& start) {
  return MinimumNormQp(s, w, Eigen::VectorXd::Constant(s.cols(), t_min), Eigen::VectorXd::Constant(s.cols(), t_max),
                       start);
}

}  // namespace rehabopt::cable_robot
