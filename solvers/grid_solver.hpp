#pragma once
// Full-factorial grid: the papers' own method, kept as a baseline. Nodes are evaluated in
// blocks, concurrently when the problem is thread-safe; the record keeps node order.
#include <vector>

#include "solvers/solver.hpp"

namespace rehabopt {

// lo, lo + step, ... up to hi; hi itself is added when the steps do not land on it.
// Throws InvalidProblemError for a step that is not a positive finite number.
std::vector<double> GridAxis(double lo, double hi, double step);

class GridSolver final : public Solver {
 public:
  // One list of node values per variable (SI).
  explicit GridSolver(std::vector<std::vector<double>> axes) : axes_(std::move(axes)) {}

  std::string name() const override { return "grid"; }
  SolverCapabilities capabilities() const override {
    return {.inequality_constraints = true, .equality_constraints = false,
            .needs_finite_bounds = true, .needs_budget = false, .uses_gradient = false,
            .can_skip_failures = true};
  }
  long long num_nodes() const;

 protected:
  void Validate(const OptimizationProblem& problem, const SolverOptions& options) const override;
  SolveResult DoSolve(EvaluationContext& context) const override;

 private:
  std::vector<std::vector<double>> axes_;
};

}  // namespace rehabopt
