#include "solvers/multistart.hpp"

#include <tbb/parallel_for.h>

#include <cmath>

namespace rehabopt {
namespace {

// The problem with another start point; everything else passes through.
class StartedAt final : public OptimizationProblem {
 public:
  StartedAt(const OptimizationProblem& p, Eigen::VectorXd x0) : p_(p), x0_(std::move(x0)) {}
  std::vector<std::string> variable_names() const override { return p_.variable_names(); }
  Eigen::VectorXd lower() const override { return p_.lower(); }
  Eigen::VectorXd upper() const override { return p_.upper(); }
  Eigen::VectorXd initial() const override { return x0_; }
  Eigen::VectorXd constraint_lower() const override { return p_.constraint_lower(); }
  Eigen::VectorXd constraint_upper() const override { return p_.constraint_upper(); }
  bool maximize() const override { return p_.maximize(); }
  bool thread_safe() const override { return p_.thread_safe(); }
  bool has_gradient() const override { return p_.has_gradient(); }
  void Evaluate(std::span<const double> x, PointValue& v) const override { p_.Evaluate(x, v); }
  void EvaluateWithGradient(std::span<const double> x, PointValue& v, PointDerivatives& d) const override {
    p_.EvaluateWithGradient(x, v, d);
  }
  int num_residuals() const override { return p_.num_residuals(); }

 private:
  const OptimizationProblem& p_;
  Eigen::VectorXd x0_;
};

}  // namespace

void MultiStartSolver::Validate(const OptimizationProblem& problem, const SolverOptions& options) const {
  if (starts_->dimension() != problem.num_variables()) {
    throw InvalidProblemError(name() + ": start points have " + std::to_string(starts_->dimension()) +
                              " coordinates, the problem has " + std::to_string(problem.num_variables()));
  }
  if (starts_->size() < 1) throw InvalidProblemError(name() + ": no start points");
  if (options.max_evaluations > 0 && options.max_evaluations < starts_->size()) {
    throw InvalidProblemError(name() + ": max_evaluations = " + std::to_string(options.max_evaluations) +
                              " is less than one evaluation per start (" + std::to_string(starts_->size()) + ")");
  }
  if (!(merge_tolerance_ >= 0 && std::isfinite(merge_tolerance_))) {
    throw InvalidProblemError(name() + ": merge_tolerance must be a finite number >= 0");
  }
}

SolveResult MultiStartSolver::SolveStart(const OptimizationProblem& problem, const SolverOptions& options,
                                         int start) const {
  if (start < 0 || start >= num_starts()) {
    throw InvalidProblemError(name() + ": no start " + std::to_string(start) + " (it has " +
                              std::to_string(num_starts()) + ")");
  }
  SolverOptions local_options = options;
  if (local_options.max_evaluations > 0) local_options.max_evaluations /= num_starts();
  Eigen::VectorXd x0(problem.num_variables());
  starts_->Point(start, x0);
  return local_->Solve(StartedAt(problem, std::move(x0)), local_options);
}

SolveResult MultiStartSolver::DoSolve(EvaluationContext& context) const {
  const OptimizationProblem& p = context.problem();
  const auto n = static_cast<std::size_t>(starts_->size());
  std::vector<SolveResult> runs(n);
  std::vector<Eigen::VectorXd> x0(n, Eigen::VectorXd(p.num_variables()));
  for (std::size_t i = 0; i < n; ++i) starts_->Point(static_cast<long long>(i), x0[i]);
  auto solve = [&](int i) { return SolveStart(p, context.options(), i); };
  const bool elsewhere = runner_ && runner_->SolveStarts(runs, solve);
  if (!elsewhere && p.thread_safe() && local_->capabilities().reentrant) {
    tbb::parallel_for(0, static_cast<int>(n), [&](int i) { runs[i] = solve(i); });
  } else if (!elsewhere) {
    for (std::size_t i = 0; i < n; ++i) runs[i] = solve(static_cast<int>(i));
  }

  std::vector<SolveResult::LocalRun> local_runs;
  std::optional<Termination> failure;
  std::string failure_message;
  for (std::size_t i = 0; i < n; ++i) {
    const int offset = context.num_evaluations();
    SolveResult& r = runs[i];
    local_runs.push_back({std::vector<double>(x0[i].data(), x0[i].data() + x0[i].size()), r.termination, r.message,
                          r.num_evaluations, r.has_best() ? offset + r.best_index : -1});
    if ((IsFailure(r.termination) || r.termination == Termination::kInterrupted) && !failure) {
      failure = r.termination;
      failure_message = "start " + std::to_string(i) + ": " + r.message;
    }
    context.Adopt(std::move(r.history), static_cast<int>(i));
  }

  const std::string summary = std::to_string(n) + " starts";
  SolveResult result = failure ? context.Finish(*failure, failure_message)
                               : context.Finish(Termination::kConverged, summary);
  // Merge the starts' optima: same point within the tolerance, on every variable's range.
  const Eigen::VectorXd range = p.upper() - p.lower();
  const double sign = p.maximize() ? -1.0 : 1.0;
  for (std::size_t i = 0; i < n; ++i) {
    const int b = local_runs[i].best_index;
    if (b < 0) continue;
    const Evaluation& e = result.history[b];
    auto same = [&](const SolveResult::DistinctOptimum& o) {
      const Evaluation& other = result.history[o.best_index];
      if (other.feasible != e.feasible) return false;
      for (int k = 0; k < p.num_variables(); ++k) {
        const double scale = std::isfinite(range[k]) && range[k] > 0 ? range[k] : 1.0;
        if (std::abs(other.x[k] - e.x[k]) > merge_tolerance_ * scale) return false;
      }
      return true;
    };
    auto it = std::find_if(result.optima.begin(), result.optima.end(), same);
    if (it == result.optima.end()) {
      result.optima.push_back({b, {static_cast<int>(i)}});
    } else {
      it->starts.push_back(static_cast<int>(i));
      const Evaluation& kept = result.history[it->best_index];
      if (sign * e.value.objective < sign * kept.value.objective) it->best_index = b;
    }
  }
  std::stable_sort(result.optima.begin(), result.optima.end(), [&](const auto& a, const auto& b) {
    const Evaluation &ea = result.history[a.best_index], &eb = result.history[b.best_index];
    if (ea.feasible != eb.feasible) return ea.feasible;
    return sign * ea.value.objective < sign * eb.value.objective;
  });
  result.local_runs = std::move(local_runs);
  if (!failure) result.message = summary + ", " + std::to_string(result.optima.size()) + " distinct optima";
  return result;
}

}  // namespace rehabopt
