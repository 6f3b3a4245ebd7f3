#pragma once
// Multi-start: one local solve from each point of a PointSet (Sobol, LHS, grid, list),
// run concurrently (TBB) when the problem and the local back-end allow it. Every start's
// record is kept, in start order, so the result does not depend on the thread count; the
// starts' optima are merged when they lie within `merge_tolerance` of each other (as a
// fraction of each variable's range). max_evaluations is shared equally by the starts.
#include <memory>

#include "solvers/sampling.hpp"

namespace rehabopt {

class MultiStartSolver final : public Solver {
 public:
  MultiStartSolver(std::unique_ptr<Solver> local, std::unique_ptr<PointSet> starts, double merge_tolerance)
      : local_(std::move(local)), starts_(std::move(starts)), merge_tolerance_(merge_tolerance) {}

  std::string name() const override { return "multistart:" + local_->name(); }
  SolverCapabilities capabilities() const override { return local_->capabilities(); }

 protected:
  void Validate(const OptimizationProblem& problem, const SolverOptions& options) const override;
  SolveResult DoSolve(EvaluationContext& context) const override;

 private:
  std::unique_ptr<Solver> local_;
  std::unique_ptr<PointSet> starts_;
  double merge_tolerance_;
};

}  // namespace rehabopt
