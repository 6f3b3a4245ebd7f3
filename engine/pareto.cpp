#include "engine/pareto.hpp"

#include <cmath>

#include "solvers/pareto.hpp"

namespace rehabopt {
namespace {

// One sub-problem: minimise sum_k w_k n_k (weighted sum) or n_0 subject to n_k <= eps_k
// (epsilon constraint), where n_k is objective k minimised and normalised by the anchors'
// ideal and nadir values.
class Scalarized final : public OptimizationProblem {
 public:
  // `start`: where a local back-end starts (empty: the study's initial design).
  Scalarized(const StudyProblem& base, std::vector<double> weights, std::vector<double> epsilon,
             std::vector<double> ideal, std::vector<double> span, std::vector<double> start = {})
      : base_(base), weights_(std::move(weights)), epsilon_(std::move(epsilon)), ideal_(std::move(ideal)),
        span_(std::move(span)), start_(std::move(start)) {}

  std::vector<std::string> variable_names() const override { return base_.variable_names(); }
  Eigen::VectorXd lower() const override { return base_.lower(); }
  Eigen::VectorXd upper() const override { return base_.upper(); }
  Eigen::VectorXd initial() const override {
    return start_.empty() ? base_.initial() : Eigen::Map<const Eigen::VectorXd>(start_.data(), static_cast<Eigen::Index>(start_.size()));
  }
  Eigen::VectorXd constraint_lower() const override {
    Eigen::VectorXd l = base_.constraint_lower();
    l.conservativeResize(l.size() + static_cast<Eigen::Index>(epsilon_.size()));
    l.tail(epsilon_.size()).setConstant(-std::numeric_limits<double>::infinity());
    return l;
  }
  Eigen::VectorXd constraint_upper() const override {
    Eigen::VectorXd u = base_.constraint_upper();
    const auto m = u.size();
    u.conservativeResize(m + static_cast<Eigen::Index>(epsilon_.size()));
    for (std::size_t k = 0; k < epsilon_.size(); ++k) u[m + static_cast<Eigen::Index>(k)] = epsilon_[k];
    return u;
  }
  bool thread_safe() const override { return base_.thread_safe(); }

  void Evaluate(std::span<const double> x, PointValue& v) const override {
    base_.Evaluate(x, v);
    if (!v.status.ok()) return;
    const std::vector<double> f = base_.MinimisedObjectives(v);
    std::vector<double> n(f.size());
    for (std::size_t k = 0; k < f.size(); ++k) n[k] = (f[k] - ideal_[k]) / span_[k];
    if (epsilon_.empty()) {
      v.objective = 0.0;
      for (std::size_t k = 0; k < n.size(); ++k) v.objective += weights_[k] * n[k];
    } else {
      v.objective = n[0];
      for (std::size_t k = 1; k < n.size(); ++k) v.constraints.push_back(n[k]);
    }
  }

 private:
  const StudyProblem& base_;
  std::vector<double> weights_, epsilon_, ideal_, span_, start_;
};

// A sweep that stopped before its last sub-problem: interrupted, or out of evaluations.
SolveResult StoppedEarly(EvaluationContext& record, const std::string& done) {
  if (InterruptRequested()) return record.Finish(Termination::kInterrupted, "interrupted on request (Ctrl-C) after " + done);
  return record.Finish(Termination::kMaxEvaluations,
                       std::to_string(StudyLimits::kEvaluations) + " evaluations (a run's limit) after " + done);
}

}  // namespace

// A sub-problem's evaluations in the base problem's terms (its objective: the study's first;
// its constraints: the study's), for the record.
void ToBaseTerms(const Study& s, const StudyProblem& base, std::vector<Evaluation>& history) {
  for (Evaluation& e : history) {
    e.value.constraints.resize(static_cast<std::size_t>(base.num_constraints()));
    if (e.value.status.ok()) e.value.objective = e.value.outputs[base.OutputIndex(s.objective)];
  }
}

SolveResult PolishFront(const Study& s, const StudyProblem& base, const SolverOptions& options,
                        const std::function<std::unique_ptr<Solver>()>& make_solver,
                        const std::vector<std::pair<std::vector<double>, PointValue>>& members,
                        EvaluationObserver observer) {
  EvaluationContext record(base, options, std::move(observer));
  const std::size_t k = s.objectives.size();
  // Normalised between the members' best and worst values, as the sweep's between its anchors.
  std::vector<double> ideal(k, INFINITY), nadir(k, -INFINITY), span(k);
  for (const auto& [x, v] : members) {
    const std::vector<double> f = base.MinimisedObjectives(v);
    for (std::size_t j = 0; j < k; ++j) ideal[j] = std::min(ideal[j], f[j]), nadir[j] = std::max(nadir[j], f[j]);
  }
  for (std::size_t j = 0; j < k; ++j) {
    const double d = nadir[j] - ideal[j];
    span[j] = d > 1e-12 * (1.0 + std::abs(ideal[j])) ? d : 1.0;
  }
  int member = 0, failed = 0;
  for (const auto& [x, v] : members) {
    if (InterruptRequested()) {
      return record.Finish(Termination::kInterrupted,
                           "interrupted on request (Ctrl-C) after " + std::to_string(member) + " members");
    }
    // The other objectives kept at least as good as the member's own values.
    const std::vector<double> f = base.MinimisedObjectives(v);
    std::vector<double> eps;
    for (std::size_t j = 1; j < k; ++j) eps.push_back((f[j] - ideal[j]) / span[j]);
    SolveResult r = make_solver()->Solve(Scalarized(base, {}, eps, ideal, span, x), options);
    ToBaseTerms(s, base, r.history);
    record.Adopt(std::move(r.history), member++);
    // A failed evaluation ends that member's solve only; an evaluator's error (a bug or bad
    // input) or an interrupt ends the polishing.
    if (r.termination == Termination::kEvaluatorError || r.termination == Termination::kInterrupted) {
      return record.Finish(r.termination, "member " + std::to_string(member - 1) + ": " + r.message);
    }
    failed += IsFailure(r.termination) ? 1 : 0;
  }
  return record.Finish(Termination::kConverged,
                       std::to_string(member) + " front members polished" +
                           (failed ? " (" + std::to_string(failed) + " ended by a failed evaluation)" : ""));
}

SolveResult ParetoSweep(const Study& s, const StudyProblem& base, const SolverOptions& options,
                        const std::function<std::unique_ptr<Solver>()>& make_solver, EvaluationObserver observer) {
  const int k = static_cast<int>(s.objectives.size());
  EvaluationContext record(base, options, std::move(observer));
  int sub = 0;
  std::optional<Termination> failure;
  std::string failure_message;
  // Solves one sub-problem and hands its evaluations to the record, back in the base
  // problem's terms; returns the sub-problem's best feasible point, if any.
  // No sub-problem starts after a Ctrl-C, or once the sub-problems together have made as
  // many evaluations as one run may (each has the run's budget).
  auto stopped = [&] { return InterruptRequested() || record.num_evaluations() >= StudyLimits::kEvaluations; };
  auto solve = [&](const Scalarized& problem) -> std::optional<PointValue> {
    if (stopped()) return std::nullopt;
    SolveResult r = make_solver()->Solve(problem, options);
    std::optional<PointValue> best;
    if (r.has_best() && r.best().feasible) best = r.best().value;
    if ((IsFailure(r.termination) || r.termination == Termination::kInterrupted) && !failure) {
      failure = r.termination;
      failure_message = "sub-problem " + std::to_string(sub) + ": " + r.message;
    }
    ToBaseTerms(s, base, r.history);
    record.Adopt(std::move(r.history), sub++);
    return best;
  };

  // Anchors: each objective alone; they span the front from its ideal to its nadir point.
  std::vector<double> ideal(k, INFINITY), nadir(k, -INFINITY);
  for (int a = 0; a < k; ++a) {
    std::vector<double> w(k, 0.0);
    w[a] = 1.0;
    const auto best = solve(Scalarized(base, w, {}, std::vector<double>(k, 0.0), std::vector<double>(k, 1.0)));
    if (!best && stopped() && !failure) return StoppedEarly(record, "the anchors");
    if (!best) {
      return record.Finish(failure.value_or(Termination::kSolverFailure),
                           failure ? failure_message
                                   : "no feasible design when optimising " + s.objectives[a].first.label + " alone");
    }
    const std::vector<double> f = base.MinimisedObjectives(*best);
    for (int j = 0; j < k; ++j) ideal[j] = std::min(ideal[j], f[j]), nadir[j] = std::max(nadir[j], f[j]);
  }
  std::vector<double> span(k);
  for (int j = 0; j < k; ++j) {
    const double d = nadir[j] - ideal[j];
    span[j] = d > 1e-12 * (1.0 + std::abs(ideal[j])) ? d : 1.0;  // objectives that do not conflict
  }

  const int divisions = s.pareto.points - 1;
  if (s.pareto.method == ParetoSettings::Method::kWeightedSum) {
    const auto weights = SimplexWeights(k, divisions);
    for (std::size_t i = static_cast<std::size_t>(k); i < weights.size() && !stopped(); ++i) {
      solve(Scalarized(base, weights[i], {}, ideal, span));
    }
  } else {
    // Levels 0, 1/d, ..., 1 of every objective but the first, in normalised units.
    std::vector<int> level(k - 1, 0);
    while (!stopped()) {
      std::vector<double> eps;
      for (int l : level) eps.push_back(static_cast<double>(l) / divisions);
      solve(Scalarized(base, {}, eps, ideal, span));
      int j = 0;
      while (j < k - 1 && ++level[j] > divisions) level[j++] = 0;
      if (j == k - 1) break;
    }
  }
  const std::string summary = std::to_string(sub) + " sub-problems (" + std::to_string(k) + " anchors)";
  if (failure) return record.Finish(*failure, failure_message);
  if (stopped()) return StoppedEarly(record, summary);
  return record.Finish(Termination::kConverged, summary);
}

}  // namespace rehabopt
