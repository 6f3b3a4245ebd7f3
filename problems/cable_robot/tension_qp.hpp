#pragma once
// The minimum-norm tensions of any cable robot: for a structure matrix S (n x m, rank n)
// and wrench w,  min |T|^2  such that  S T = w,  t_min_i <= T_i <= t_max_i,  by an exact primal
// active-set method (Nocedal & Wright, Numerical Optimization, 2nd ed., algorithm 16.3)
// from a feasible start, e.g. the margin LP's tensions. Each step solves an n x n system on
// the cables not at a limit; it ends at the optimum (KKT multipliers of the limits >= 0) in
// finitely many steps. Pure Eigen, no state: safe from any number of threads.
#include <Eigen/Core>
#include <string>

namespace rehabopt::cable_robot {

struct MinimumNormResult {
  bool solved = false;
  Eigen::VectorXd tensions;
  int iterations = 0;
  std::string message;  // why not solved
};

// `start` must satisfy S T = w and the limits to round-off (it is clipped to the limits).
MinimumNormResult MinimumNormTensions(const Eigen::MatrixXd& structure, const Eigen::VectorXd& wrench,
                                      const Eigen::VectorXd& t_min, const Eigen::VectorXd& t_max,
                                      const Eigen::VectorXd& start);
// With the same limits for every cable.
inline MinimumNormResult MinimumNormTensions(const Eigen::MatrixXd& structure, const Eigen::VectorXd& wrench,
                                             double t_min, double t_max, const Eigen::VectorXd& start) {
  const Eigen::Index m = structure.cols();
  return MinimumNormTensions(structure, wrench, Eigen::VectorXd::Constant(m, t_min), Eigen::VectorXd::Constant(m, t_max),
                             start);
}

}  // namespace rehabopt::cable_robot
