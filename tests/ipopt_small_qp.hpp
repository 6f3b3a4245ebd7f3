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

}  // namespace rehabopt::cable_robot
