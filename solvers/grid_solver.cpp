#include "solvers/grid_solver.hpp"

#include <cmath>

namespace rehabopt {

std::vector<double> GridAxis(double lo, double hi, double step) {
  if (!(std::isfinite(step) && step > 0.0)) {
    throw InvalidProblemError("grid step must be a positive finite number, got " + std::to_string(step));
  }
  if (!(std::isfinite(lo) && std::isfinite(hi) && lo <= hi)) {
    throw InvalidProblemError("grid axis needs finite bounds lo <= hi");
  }
  const double count = std::floor((hi - lo) / step + 1e-9);
  if (count > 1e7) throw InvalidProblemError("grid step " + std::to_string(step) + " gives more than 1e7 nodes on one axis");
  std::vector<double> nodes;
  for (double k = 0; k <= count; k += 1.0) nodes.push_back(lo + k * step);
  if (hi - nodes.back() > 1e-9 * step) nodes.push_back(hi);
  return nodes;
}

long long GridSolver::num_nodes() const {
  long long n = 1;
  for (const auto& a : axes_) n *= static_cast<long long>(a.size());
  return n;
}

void GridSolver::Validate(const OptimizationProblem& problem, const SolverOptions& options) const {
  const int n = problem.num_variables();
  if (static_cast<int>(axes_.size()) != n) {
    throw InvalidProblemError("grid: expected one axis per variable (" + std::to_string(n) +
                              "), got " + std::to_string(axes_.size()));
  }
  const Eigen::VectorXd lb = problem.lower(), ub = problem.upper();
  const auto names = problem.variable_names();
  for (int i = 0; i < n; ++i) {
    if (axes_[i].empty()) throw InvalidProblemError("grid: axis of '" + names[i] + "' has no nodes");
    for (double v : axes_[i]) {
      if (!(v >= lb[i] && v <= ub[i])) {
        throw InvalidProblemError("grid: node " + std::to_string(v) + " of '" + names[i] +
                                  "' is outside its bounds");
      }
    }
  }
  if (options.max_evaluations > 0 && num_nodes() > options.max_evaluations) {
    throw InvalidProblemError("grid: " + std::to_string(num_nodes()) +
                              " nodes exceed max_evaluations = " +
                              std::to_string(options.max_evaluations) +
                              "; raise max_evaluations or use a coarser step");
  }
}

SolveResult GridSolver::DoSolve(EvaluationContext& context) const {
  constexpr std::size_t kBlock = 1024;
  const std::size_t n = axes_.size();
  std::vector<std::size_t> counter(n, 0);  // odometer over the axes, last axis fastest
  std::vector<Eigen::VectorXd> block;
  bool done = false;
  while (!done && !context.stop()) {
    block.clear();
    while (!done && block.size() < kBlock) {
      Eigen::VectorXd x(n);
      for (std::size_t i = 0; i < n; ++i) x[i] = axes_[i][counter[i]];
      block.push_back(std::move(x));
      std::size_t i = n;
      while (i > 0) {
        --i;
        if (++counter[i] < axes_[i].size()) break;
        counter[i] = 0;
        if (i == 0) done = true;
      }
    }
    context.EvaluateBatch(block);
  }
  // Using the whole budget on the last node is still a completed grid.
  const bool all = context.num_evaluations() == num_nodes();
  if (context.stop() && !(all && *context.stop() == Termination::kMaxEvaluations)) {
    return context.Finish(*context.stop(), context.stop_message());
  }
  return context.Finish(Termination::kGridCompleted,
                        std::to_string(num_nodes()) + " nodes");
}

}  // namespace rehabopt
