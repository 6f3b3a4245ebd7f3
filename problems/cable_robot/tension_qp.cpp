#include "problems/cable_robot/tension_qp.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <vector>

namespace rehabopt::cable_robot {

MinimumNormResult MinimumNormTensions(const Eigen::MatrixXd& s, const Eigen::VectorXd& w, const Eigen::VectorXd& t_min,
                                      const Eigen::VectorXd& t_max, const Eigen::VectorXd& start) {
  const Eigen::Index n = s.rows(), m = s.cols();
  const double tol = 1e-11 * (1.0 + std::max(t_min.cwiseAbs().maxCoeff(), t_max.cwiseAbs().maxCoeff()));
  MinimumNormResult r;
  Eigen::VectorXd t = start.cwiseMax(t_min).cwiseMin(t_max);
  std::vector<int> at(m, 0);  // the working set: 0 free, -1 at t_min, +1 at t_max
  const int max_iterations = 10 * static_cast<int>(m) + 50;
  for (r.iterations = 1; r.iterations <= max_iterations; ++r.iterations) {
    // The minimiser on the face of the working set: T_F = S_F' lambda for the free cables,
    // with S_F S_F' lambda = w - S_W T_W.
    Eigen::MatrixXd free = s;
    Eigen::VectorXd fixed = Eigen::VectorXd::Zero(m);
    for (Eigen::Index i = 0; i < m; ++i) {
      if (at[i] != 0) free.col(i).setZero(), fixed[i] = t[i];
    }
    const Eigen::FullPivLU<Eigen::MatrixXd> lu(free * free.transpose());
    if (lu.rank() < n) {
      r.message = "the cables not at a limit cannot balance the wrench (rank " + std::to_string(lu.rank()) + " < " +
                  std::to_string(n) + ")";
      return r;
    }
    const Eigen::VectorXd lambda = lu.solve(w - s * fixed);
    const Eigen::VectorXd target = free.transpose() * lambda + fixed;
    const Eigen::VectorXd step = target - t;
    if (step.lpNorm<Eigen::Infinity>() <= tol) {
      // Optimal unless a limit's multiplier is negative: then that cable leaves its limit.
      t = target;
      const Eigen::VectorXd g = t - s.transpose() * lambda;
      Eigen::Index leave = -1;
      double most_negative = -tol;
      for (Eigen::Index i = 0; i < m; ++i) {
        const double mu = at[i] < 0 ? g[i] : at[i] > 0 ? -g[i] : 0.0;
        if (mu < most_negative) most_negative = mu, leave = i;
      }
      if (leave < 0) {
        r.solved = true;
        r.tensions = t;
        return r;
      }
      at[leave] = 0;
      continue;
    }
    // Towards the face's minimiser, as far as the limits allow. A cable blocks only when the
    // step moves it by more than round-off: the step lies in the null space of S and of the
    // working set, so a cable whose step is round-off is one that the null space does not
    // move (e.g. three cables of a symmetric layout with dependent columns); taking it into
    // the working set would leave free cables of rank < n. Round-off past a limit is clipped.
    double alpha = 1.0;
    Eigen::Index block = -1;
    int side = 0;
    for (Eigen::Index i = 0; i < m; ++i) {
      if (at[i] != 0 || std::abs(step[i]) <= tol) continue;
      if (step[i] < 0 && (t_min[i] - t[i]) / step[i] < alpha) alpha = (t_min[i] - t[i]) / step[i], block = i, side = -1;
      if (step[i] > 0 && (t_max[i] - t[i]) / step[i] < alpha) alpha = (t_max[i] - t[i]) / step[i], block = i, side = 1;
    }
    t = (t + std::max(alpha, 0.0) * step).cwiseMax(t_min).cwiseMin(t_max);
    if (block >= 0) at[block] = side, t[block] = side < 0 ? t_min[block] : t_max[block];
  }
  r.message = "the active-set method did not end in " + std::to_string(max_iterations) + " steps";
  return r;
}

}  // namespace rehabopt::cable_robot
