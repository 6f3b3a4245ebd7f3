#include "solvers/solver.hpp"

#include <tbb/parallel_for.h>

#include <atomic>
#include <climits>
#include <cmath>
#include <sstream>

namespace rehabopt {

void OptimizationProblem::EvaluateWithGradient(std::span<const double>, PointValue&, PointDerivatives&) const {
  throw std::logic_error("OptimizationProblem: has_gradient() is true but EvaluateWithGradient is missing");
}

bool SolverOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  auto nonneg = [](double v) { return std::isfinite(v) && v >= 0.0; };
  if (!nonneg(xtol_rel)) return fail("xtol_rel must be a finite number >= 0");
  if (!nonneg(ftol_rel)) return fail("ftol_rel must be a finite number >= 0");
  if (!nonneg(ftol_abs)) return fail("ftol_abs must be a finite number >= 0");
  if (max_evaluations < 0) return fail("max_evaluations must be >= 0 (0: no limit)");
  if (!nonneg(max_time_seconds)) return fail("max_time_s must be a finite number >= 0 (0: no limit)");
  if (!nonneg(constraint_tolerance)) return fail("constraint_tolerance must be a finite number >= 0");
  if (!std::isfinite(failure_penalty)) return fail("failure_penalty must be a finite number");
  if (evaluation_retries < 0) return fail("evaluation_retries must be >= 0");
  return true;
}

std::string_view TerminationName(Termination t) {
  switch (t) {
    case Termination::kConverged: return "converged";
    case Termination::kStopValueReached: return "stopval_reached";
    case Termination::kFtolReached: return "ftol_reached";
    case Termination::kXtolReached: return "xtol_reached";
    case Termination::kMaxEvaluations: return "max_evaluations";
    case Termination::kMaxIterations: return "max_iterations";
    case Termination::kMaxTime: return "max_time";
    case Termination::kAllPointsEvaluated: return "all_points_evaluated";
    case Termination::kRoundoffLimited: return "roundoff_limited";
    case Termination::kInterrupted: return "interrupted";
    case Termination::kEvaluationFailed: return "evaluation_failed";
    case Termination::kEvaluatorError: return "evaluator_error";
    case Termination::kSolverFailure: return "solver_failure";
  }
  return "?";
}

std::string_view TerminationText(Termination t) {
  switch (t) {
    case Termination::kConverged: return "converged (the back-end's success criterion)";
    case Termination::kStopValueReached: return "converged: objective reached the stop value";
    case Termination::kFtolReached: return "converged: objective change below ftol";
    case Termination::kXtolReached: return "converged: step in x below xtol";
    case Termination::kMaxEvaluations: return "stopped: evaluation budget used up";
    case Termination::kMaxIterations: return "stopped: the back-end's iteration limit was reached";
    case Termination::kMaxTime: return "stopped: time limit reached";
    case Termination::kAllPointsEvaluated: return "completed: every point evaluated";
    case Termination::kRoundoffLimited: return "stopped by round-off errors; the best point is usable";
    case Termination::kInterrupted: return "interrupted: stopped on request, the record so far is kept";
    case Termination::kEvaluationFailed: return "failed: an evaluation reported a numerical failure";
    case Termination::kEvaluatorError: return "failed: an evaluator raised an error";
    case Termination::kSolverFailure: return "failed: the back-end reported an error";
  }
  return "?";
}

bool IsFailure(Termination t) {
  return t == Termination::kEvaluationFailed || t == Termination::kEvaluatorError ||
         t == Termination::kSolverFailure;
}

std::string SolveResult::BriefReport() const {
  std::ostringstream os;
  os << solver << ": " << TerminationText(termination);
  if (!message.empty()) os << " (" << message << ")";
  os << "; " << num_evaluations << " evaluations in " << wall_seconds << " s";
  if (has_best()) {
    os << "; best objective " << best().value.objective << (best().feasible ? "" : " (infeasible)");
  }
  return os.str();
}

EvaluationContext::EvaluationContext(const OptimizationProblem& problem,
                                     const SolverOptions& options, EvaluationObserver observer)
    : problem_(problem),
      options_(options),
      observer_(std::move(observer)),
      constraint_lower_(problem.constraint_lower()),
      constraint_upper_(problem.constraint_upper()),
      start_(std::chrono::steady_clock::now()) {}

double EvaluationContext::elapsed_seconds() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

int EvaluationContext::remaining_evaluations() const {
  if (options_.max_evaluations == 0) return INT_MAX;
  return std::max(0, options_.max_evaluations - num_evaluations());
}

namespace {
double Seconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

Evaluation Draft(std::span<const double> x, PointValue value, double seconds, bool for_gradient) {
  Evaluation e;
  e.x.assign(x.begin(), x.end());
  e.value = std::move(value);
  e.wall_seconds = seconds;
  e.for_gradient = for_gradient;
  return e;
}

}  // namespace

const Evaluation& EvaluationContext::Record(Evaluation e) {
  e.index = num_evaluations();
  e.violation = 0.0;
  for (std::size_t i = 0; i < e.value.constraints.size(); ++i) {
    const double g = e.value.constraints[i];
    e.violation += std::max(0.0, constraint_lower_[i] - g) + std::max(0.0, g - constraint_upper_[i]);
  }
  e.feasible = e.value.status.ok() && e.violation <= options_.constraint_tolerance;
  history_.push_back(std::move(e));
  const Evaluation& rec = history_.back();

  if (rec.value.status.ok()) {
    const double sign = problem_.maximize() ? -1.0 : 1.0;
    const Evaluation* best = best_index_ >= 0 ? &history_[best_index_] : nullptr;
    bool better = best == nullptr;
    if (best) {
      if (rec.feasible != best->feasible) {
        better = rec.feasible;
      } else if (rec.feasible) {
        better = sign * rec.value.objective < sign * best->value.objective;
      } else {
        better = rec.violation < best->violation;
      }
    }
    if (better) best_index_ = rec.index;
  } else if (!stop_ && options_.on_failure == SolverOptions::OnFailure::kAbort && !InterruptRequested()) {
    // (a failure after an interrupt, e.g. an evaluation cut short by it, ends the run as interrupted)
    stop_ = Termination::kEvaluationFailed;
    stop_message_ = rec.value.status.message;
  }
  if (observer_) observer_(rec);
  UpdateStop();
  return rec;
}

std::exception_ptr EvaluationContext::EvaluateWithRetries(const std::function<void(PointValue&)>& evaluate,
                                                          PointValue& v, int& attempts) const {
  std::exception_ptr error;
  for (attempts = 1;; ++attempts) {
    v = PointValue{};
    error = nullptr;
    try {
      evaluate(v);
    } catch (const FatalEvaluationError&) {
      throw;
    } catch (const std::exception& e) {
      v.status = EvalStatus::Failure(e.what());
      error = std::current_exception();
    } catch (...) {
      v.status = EvalStatus::Failure("unknown exception");
      error = std::current_exception();
    }
    if (v.status.ok() || v.status.interrupted() || attempts > options_.evaluation_retries) break;
  }
  if (attempts > 1 && !v.status.ok()) v.status.message += " (failed " + std::to_string(attempts) + " attempts)";
  // Under skip and penalty an exception is a failed evaluation like any other: recorded, not thrown.
  return options_.on_failure == SolverOptions::OnFailure::kAbort ? error : nullptr;
}

std::optional<Termination> EvaluationContext::stop() const {
  if (!stop_ && InterruptRequested()) return Termination::kInterrupted;
  return stop_;
}

const std::string& EvaluationContext::stop_message() const {
  static const std::string interrupted = "interrupted on request (Ctrl-C)";
  return !stop_ && InterruptRequested() ? interrupted : stop_message_;
}

void EvaluationContext::UpdateStop() {
  if (stop_) return;
  if (options_.max_evaluations > 0 && num_evaluations() >= options_.max_evaluations) {
    stop_ = Termination::kMaxEvaluations;
    stop_message_ = "max_evaluations = " + std::to_string(options_.max_evaluations);
  } else if (options_.max_time_seconds > 0 && elapsed_seconds() >= options_.max_time_seconds) {
    stop_ = Termination::kMaxTime;
    stop_message_ = "max_time_s = " + std::to_string(options_.max_time_seconds);
  } else if (InterruptRequested()) {
    stop_ = Termination::kInterrupted;
    stop_message_ = "interrupted on request (Ctrl-C)";
  }
}

const Evaluation& EvaluationContext::Evaluate(std::span<const double> x, bool for_gradient) {
  const auto t0 = std::chrono::steady_clock::now();
  PointValue v;
  int attempts = 1;
  const std::exception_ptr error = EvaluateWithRetries([&](PointValue& out) { problem_.Evaluate(x, out); }, v, attempts);
  Evaluation draft = Draft(x, std::move(v), Seconds(t0), for_gradient);
  draft.attempts = attempts;
  const Evaluation& rec = Record(std::move(draft));
  if (error) std::rethrow_exception(error);
  return rec;
}

const Evaluation& EvaluationContext::EvaluateWithGradient(std::span<const double> x, PointDerivatives& d) {
  const auto t0 = std::chrono::steady_clock::now();
  PointValue v;
  int attempts = 1;
  const std::exception_ptr error =
      EvaluateWithRetries([&](PointValue& out) { problem_.EvaluateWithGradient(x, out, d); }, v, attempts);
  Evaluation draft = Draft(x, std::move(v), Seconds(t0), false);
  draft.attempts = attempts;
  const Evaluation& rec = Record(std::move(draft));
  if (error) std::rethrow_exception(error);
  return rec;
}

void EvaluationContext::EvaluateBatch(const std::vector<Eigen::VectorXd>& xs) {
  problem_.Prefetch(xs);
  const std::size_t n = xs.size();
  std::vector<Evaluation> drafts(n);
  std::vector<std::exception_ptr> errors(n);
  std::vector<char> done(n, 0);
  auto run = [&](std::size_t i) {
    if (InterruptRequested()) return;  // the rest of the batch is left for a resumed run
    done[i] = 1;
    const auto t0 = std::chrono::steady_clock::now();
    const std::span<const double> x(xs[i].data(), static_cast<std::size_t>(xs[i].size()));
    PointValue v;
    int attempts = 1;
    errors[i] = EvaluateWithRetries([&](PointValue& out) { problem_.Evaluate(x, out); }, v, attempts);
    if (v.status.interrupted()) done[i] = 0;  // cut short: left for a resumed run, like those not started
    drafts[i] = Draft(x, std::move(v), Seconds(t0), false);
    drafts[i].attempts = attempts;
  };
  if (problem_.thread_safe()) {
    tbb::parallel_for(std::size_t{0}, n, run);
  } else {
    for (std::size_t i = 0; i < n; ++i) run(i);
  }
  // An interrupt still records every point of the batch that had finished, in order.
  for (std::size_t i = 0; i < n && done[i] && (!stop_ || *stop_ == Termination::kInterrupted); ++i) {
    Record(std::move(drafts[i]));
    if (errors[i]) std::rethrow_exception(errors[i]);
  }
  UpdateStop();
}

void EvaluationContext::Adopt(std::vector<Evaluation> records, int start) {
  for (Evaluation& e : records) {
    e.start = start;
    Record(std::move(e));
  }
}

SolveResult EvaluationContext::Finish(Termination termination, std::string message) {
  SolveResult r;
  r.termination = termination;
  r.message = std::move(message);
  r.best_index = best_index_;
  r.num_evaluations = num_evaluations();
  r.wall_seconds = elapsed_seconds();
  r.history.assign(std::make_move_iterator(history_.begin()), std::make_move_iterator(history_.end()));
  history_.clear();
  return r;
}

ConstraintComponents SplitConstraints(const OptimizationProblem& problem) {
  ConstraintComponents out;
  const Eigen::VectorXd cl = problem.constraint_lower(), cu = problem.constraint_upper();
  for (int i = 0; i < cl.size(); ++i) {
    if (cl[i] == cu[i]) {
      out.equalities.push_back({i, 1.0, cl[i]});
      continue;
    }
    if (std::isfinite(cu[i])) out.inequalities.push_back({i, 1.0, cu[i]});
    if (std::isfinite(cl[i])) out.inequalities.push_back({i, -1.0, cl[i]});
  }
  return out;
}

namespace {
void Check(bool ok, const std::string& solver, const std::string& what) {
  if (!ok) throw InvalidProblemError(solver + ": " + what);
}
}  // namespace

std::vector<std::string> ExplainUnsupported(const SolverCapabilities& caps, const ProblemShape& shape,
                                            const SolverOptions& options) {
  std::vector<std::string> why;
  if (shape.inequality_constraints > 0 && !caps.inequality_constraints) {
    why.push_back("cannot handle inequality constraints (the problem has " + std::to_string(shape.inequality_constraints) +
                  "); unsupported: use ipopt or nlopt:<method> (e.g. nlopt:LN_COBYLA; `rehabopt list`)");
  }
  if (shape.equality_constraints > 0 && !caps.equality_constraints) {
    why.push_back("cannot handle equality constraints (the problem has " + std::to_string(shape.equality_constraints) +
                  "); unsupported: use ipopt, nlopt:LN_COBYLA or nlopt:LD_SLSQP");
  }
  if (shape.infinite_bounds && caps.needs_finite_bounds) why.push_back("needs finite bounds on every variable");
  if (options.on_failure == SolverOptions::OnFailure::kSkip && !caps.can_skip_failures) {
    why.push_back("cannot skip failed evaluations (sampling back-ends and ipopt can); use on_evaluation_failure = "
                  "\"penalty\" (derivative-free back-ends) or \"abort\"");
  }
  if (options.on_failure == SolverOptions::OnFailure::kPenalty && caps.uses_gradient) {
    why.push_back("uses gradients, which a penalty value does not have (on_evaluation_failure = \"penalty\"); use a "
                  "derivative-free back-end or \"abort\"");
  }
  if (caps.multi_objective && shape.objectives < 2) {
    why.push_back("is a multi-objective method: it needs two or more [[objective]] tables (the problem has " +
                  std::to_string(shape.objectives) + ")");
  }
  if (caps.multi_objective && options.on_failure == SolverOptions::OnFailure::kPenalty) {
    why.push_back("cannot give a failed evaluation one penalty in several objectives; use on_evaluation_failure = "
                  "\"skip\" (a failed design then counts as worse than every other) or \"abort\"");
  }
  if (caps.least_squares_only && !shape.least_squares) {
    why.push_back("solves least-squares problems only; write the objective as [[residual]] tables, or use ipopt or "
                  "nlopt:<method>");
  }
  if (caps.needs_budget && options.max_evaluations <= 0 && options.max_time_seconds <= 0) {
    why.push_back("stops only on a budget; set max_evaluations or max_time_s");
  }
  return why;
}

SolveResult Solver::Solve(const OptimizationProblem& problem, const SolverOptions& options,
                          EvaluationObserver observer) const {
  const std::string who = name();
  std::string why;
  Check(options.IsValid(&why), who, why);

  const Eigen::VectorXd lb = problem.lower(), ub = problem.upper(), x0 = problem.initial();
  const auto names = problem.variable_names();
  const int n = static_cast<int>(lb.size());
  Check(n > 0, who, "the problem has no design variables");
  Check(ub.size() == n && x0.size() == n && static_cast<int>(names.size()) == n, who,
        "bounds, initial point and names must have one entry per variable: expected " +
            std::to_string(n) + ", got upper " + std::to_string(ub.size()) + ", initial " +
            std::to_string(x0.size()) + ", names " + std::to_string(names.size()));
  ProblemShape shape;
  for (int i = 0; i < n; ++i) {
    const std::string var = "variable '" + names[i] + "'";
    Check(!std::isnan(lb[i]) && !std::isnan(ub[i]), who, var + ": bound is NaN");
    Check(lb[i] <= ub[i], who, var + ": lower bound " + std::to_string(lb[i]) +
                                   " > upper bound " + std::to_string(ub[i]));
    Check(std::isfinite(x0[i]) && lb[i] <= x0[i] && x0[i] <= ub[i], who,
          var + ": initial value " + std::to_string(x0[i]) + " is outside [" +
              std::to_string(lb[i]) + ", " + std::to_string(ub[i]) + "]");
    shape.infinite_bounds = shape.infinite_bounds || !std::isfinite(lb[i]) || !std::isfinite(ub[i]);
  }
  const Eigen::VectorXd cl = problem.constraint_lower(), cu = problem.constraint_upper();
  Check(cl.size() == cu.size(), who, "constraint bounds must have equal sizes: expected " +
                                         std::to_string(cl.size()) + ", got " + std::to_string(cu.size()));
  for (int i = 0; i < cl.size(); ++i) {
    const std::string c = "constraint " + std::to_string(i);
    Check(!std::isnan(cl[i]) && !std::isnan(cu[i]), who, c + ": bound is NaN");
    Check(cl[i] <= cu[i], who, c + ": lower bound " + std::to_string(cl[i]) + " > upper bound " +
                                   std::to_string(cu[i]));
    if (cl[i] == cu[i]) {
      ++shape.equality_constraints;
    } else if (std::isfinite(cl[i]) || std::isfinite(cu[i])) {
      ++shape.inequality_constraints;
    }
  }
  shape.least_squares = problem.num_residuals() > 0;
  shape.objectives = problem.num_objectives();
  const std::vector<std::string> unsupported = ExplainUnsupported(capabilities(), shape, options);
  Check(unsupported.empty(), who, unsupported.empty() ? "" : unsupported.front());
  Validate(problem, options);

  EvaluationContext context(problem, options, std::move(observer));
  SolveResult result;
  try {
    result = DoSolve(context);
  } catch (const FatalEvaluationError&) {
    throw;
  } catch (const std::exception& e) {
    result = context.Finish(Termination::kEvaluatorError, e.what());
  } catch (...) {
    result = context.Finish(Termination::kEvaluatorError, "unknown exception");
  }
  result.solver = who;
  return result;
}

}  // namespace rehabopt
