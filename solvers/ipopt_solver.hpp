#pragma once
// Ipopt back-end (3.11, C++ TNLP interface): bounds and lb <= g <= ub passed through,
// gradients analytic when the problem has them, else finite differences; the Hessian by
// limited-memory quasi-Newton. A failed evaluation returns false to Ipopt, which cuts the
// step back when on_failure = kSkip; with kAbort the run stops. Exceptions are captured in
// the callbacks and rethrown after Ipopt has returned.
#include <string>

#include "solvers/solver.hpp"

namespace rehabopt {

class IpoptSolver final : public Solver {
 public:
  std::string name() const override { return "ipopt"; }
  SolverCapabilities capabilities() const override {
    return {.inequality_constraints = true, .equality_constraints = true, .needs_finite_bounds = false,
            .needs_budget = false, .uses_gradient = true, .can_skip_failures = true,
            .reentrant = false};  // Debian's Ipopt uses sequential MUMPS, which has global state
  }

 protected:
  void Validate(const OptimizationProblem& problem, const SolverOptions& options) const override;
  SolveResult DoSolve(EvaluationContext& context) const override;
};

// "" when Ipopt accepts every option (name and value), else what it refused.
std::string CheckIpoptOptions(const std::map<std::string, SolverOptions::OptionValue>& options);

}  // namespace rehabopt
