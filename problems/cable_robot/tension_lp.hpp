#pragma once
// The tension margin of any cable robot as a linear programme, solved by GLPK's simplex
// (Debian's libglpk): for a structure matrix S (n x m), wrench w and each cable's limits,
//   max s  such that  S T = w,  t_min_i + s <= T_i <= t_max_i - s  (s <= min_i (t_max_i - t_min_i) / 2).
// Safe to call from many threads at once: GLPK keeps its environment per thread when it is
// built with thread-local storage (Debian's is; checked at the first call, and without it
// calls take turns), and every call builds its own problem object.
#include <Eigen/Core>
#include <string>

namespace rehabopt::cable_robot {

struct MarginLpResult {
  bool solved = false;
  double margin = 0.0;
  Eigen::VectorXd tensions;  // where the margin is reached
  std::string message;       // why not solved
};

MarginLpResult SolveMarginLp(const Eigen::MatrixXd& structure, const Eigen::VectorXd& wrench,
                             const Eigen::VectorXd& t_min, const Eigen::VectorXd& t_max);
// With the same limits for every cable.
inline MarginLpResult SolveMarginLp(const Eigen::MatrixXd& structure, const Eigen::VectorXd& wrench, double t_min,
                                    double t_max) {
  const Eigen::Index m = structure.cols();
  return SolveMarginLp(structure, wrench, Eigen::VectorXd::Constant(m, t_min), Eigen::VectorXd::Constant(m, t_max));
}

// Whether this process's GLPK keeps its state per thread (else SolveMarginLp serialises).
bool GlpkIsThreadLocal();

}  // namespace rehabopt::cable_robot
