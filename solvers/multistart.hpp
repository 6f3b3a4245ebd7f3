#pragma once
// Multi-start: one local solve from each point of a PointSet (Sobol, LHS, grid, list),
// run concurrently (TBB) when the problem and the local back-end allow it, or handed to a
// StartRunner (other processes) when one is given and takes them. Every start's
// record is kept, in start order, so the result does not depend on the thread count; the
// starts' optima are merged when they lie within `merge_tolerance` of each other (as a
// fraction of each variable's range). max_evaluations is shared equally by the starts.
#include <functional>
#include <memory>

#include "solvers/sampling.hpp"

namespace rehabopt {

// Where starts may be solved besides this process: the engine hands them to the ranks of
// an `mpirun ... run` (engine/start_ranks.hpp).
class StartRunner {
 public:
  virtual ~StartRunner() = default;
  // Fills runs[i] for every start i < runs.size(): some by solve_here(i), the others
  // elsewhere, each as solve_here(i) would. False, having solved nothing, when it cannot
  // now: the starts are then solved here.
  virtual bool SolveStarts(std::vector<SolveResult>& runs, const std::function<SolveResult(int)>& solve_here) = 0;
};

class MultiStartSolver final : public Solver {
 public:
  MultiStartSolver(std::unique_ptr<Solver> local, std::unique_ptr<PointSet> starts, double merge_tolerance,
                   StartRunner* runner = nullptr)
      : local_(std::move(local)), starts_(std::move(starts)), merge_tolerance_(merge_tolerance), runner_(runner) {}

  std::string name() const override { return "multistart:" + local_->name(); }
  SolverCapabilities capabilities() const override { return local_->capabilities(); }
  int num_starts() const { return static_cast<int>(starts_->size()); }
  // Start `start`'s local run, as a Solve with these options makes it (for the rank it was
  // handed to).
  SolveResult SolveStart(const OptimizationProblem& problem, const SolverOptions& options, int start) const;

 protected:
  void Validate(const OptimizationProblem& problem, const SolverOptions& options) const override;
  SolveResult DoSolve(EvaluationContext& context) const override;

 private:
  std::unique_ptr<Solver> local_;
  std::unique_ptr<PointSet> starts_;
  double merge_tolerance_;
  StartRunner* runner_;
};

}  // namespace rehabopt
