#pragma once
// Ceres back-end for least-squares problems (OptimizationProblem::num_residuals() > 0):
// residuals and their Jacobian (analytic or finite differences) through the recording
// context, variable bounds as Ceres parameter bounds, Solver::Summary mapped into the
// result. Ceres cannot take general constraints: such a problem is refused before it runs.
#include <string>

#include "solvers/solver.hpp"

namespace rehabopt {

class CeresSolver final : public Solver {
 public:
  std::string name() const override { return "ceres"; }
  SolverCapabilities capabilities() const override {
    return {.inequality_constraints = false, .equality_constraints = false, .needs_finite_bounds = false,
            .needs_budget = false, .uses_gradient = true, .can_skip_failures = true, .reentrant = true,
            .least_squares_only = true};
  }

 protected:
  void Validate(const OptimizationProblem& problem, const SolverOptions& options) const override;
  SolveResult DoSolve(EvaluationContext& context) const override;
};

// "" when every option is one the back-end knows, with a valid value.
std::string CheckCeresOptions(const std::map<std::string, SolverOptions::OptionValue>& options);

}  // namespace rehabopt
