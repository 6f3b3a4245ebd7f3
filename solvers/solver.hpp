#pragma once
// One checked entry point for every back-end (Drake's SolverBase): Solver::Solve validates
// the problem and options once, then hands a recording EvaluationContext to the back-end.
// Outcomes are values (SolveResult); only invalid input throws (InvalidProblemError).
#include <chrono>
#include <cstdint>
#include <deque>
#include <exception>
#include <functional>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "evaluators/interrupt.hpp"
#include "solvers/problem.hpp"

namespace rehabopt {

struct SolverOptions {
  double xtol_rel = 1e-8;        // 0 disables
  double ftol_rel = 0.0;         // 0 disables
  double ftol_abs = 0.0;         // 0 disables
  int max_evaluations = 2000;    // every evaluation counts, finite-difference ones too; 0: none
  double max_time_seconds = 0.0; // 0: no limit
  double constraint_tolerance = 1e-8;  // a point is feasible when its violation is <= this
  std::uint64_t seed = 1;              // for stochastic back-ends
  enum class FiniteDifference { kForward, kCentral };
  FiniteDifference finite_difference = FiniteDifference::kCentral;
  // What a failed evaluation (a failure status or an evaluator's exception, after its
  // retries) does: end the run; count as an infeasible point and go on (back-ends that can
  // skip: sampling, Ipopt); or go on with `failure_penalty` as the back-end's objective and
  // the constraints on their bounds (derivative-free back-ends). Every failure is recorded
  // with its message whatever the policy.
  enum class OnFailure { kAbort, kSkip, kPenalty };
  OnFailure on_failure = OnFailure::kAbort;
  double failure_penalty = 0.0;  // SI, in the objective's sense (large when minimising)
  int evaluation_retries = 0;    // attempts after the first before an evaluation counts as failed
  // Options passed to the back-end as they are (e.g. Ipopt's "tol", "print_level").
  using OptionValue = std::variant<std::int64_t, double, std::string>;
  std::map<std::string, OptionValue> backend_options;

  bool IsValid(std::string* why) const;
};

enum class Termination {
  kConverged,         // the back-end's own success criterion
  kStopValueReached,
  kFtolReached,
  kXtolReached,
  kMaxEvaluations,
  kMaxIterations,
  kMaxTime,
  kAllPointsEvaluated,
  kRoundoffLimited,   // stopped by round-off; the best point is still usable
  kInterrupted,       // RequestInterrupt() (Ctrl-C): the record so far is kept
  kEvaluationFailed,  // an evaluation returned a failure status
  kEvaluatorError,    // an evaluation threw; the message is the exception's
  kSolverFailure,
};
std::string_view TerminationName(Termination t);  // "xtol_reached"
std::string_view TerminationText(Termination t);  // a sentence for people
bool IsFailure(Termination t);

struct Evaluation {
  int index = 0;
  std::vector<double> x;
  PointValue value;
  double violation = 0.0;  // sum of bound excesses of the constraints
  bool feasible = false;   // status ok and violation <= tolerance
  double wall_seconds = 0.0;
  bool for_gradient = false;  // a finite-difference probe
  int start = -1;             // multi-start: which start's local run made it
  int attempts = 1;           // evaluation_retries: how many times it was evaluated
};

struct SolveResult {
  std::string solver;
  Termination termination = Termination::kSolverFailure;
  std::string message;
  int best_index = -1;  // into history: feasible first, then lowest objective (or violation)
  int num_evaluations = 0;
  double wall_seconds = 0.0;
  std::vector<Evaluation> history;

  // Multi-start only: one entry per start, and the distinct optima they reached.
  struct LocalRun {
    std::vector<double> start;
    Termination termination;
    std::string message;
    int evaluations;
    int best_index;  // into history, -1 if none
  };
  struct DistinctOptimum {
    int best_index;           // into history
    std::vector<int> starts;  // the starts that reached it
  };
  std::vector<LocalRun> local_runs;
  std::vector<DistinctOptimum> optima;  // best first

  bool has_best() const { return best_index >= 0; }
  const Evaluation& best() const { return history.at(best_index); }
  std::string BriefReport() const;
};

class InvalidProblemError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

// A failure around an evaluation rather than of it (the record cannot be written): never
// retried, never skipped or penalised, and it leaves Solve as the exception it is.
class FatalEvaluationError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct SolverCapabilities {
  bool inequality_constraints = false;
  bool equality_constraints = false;
  bool needs_finite_bounds = false;
  bool needs_budget = false;  // global methods stop only on max_evaluations / max_time
  bool uses_gradient = false;
  bool can_skip_failures = false;
  bool reentrant = true;  // several instances may run at once in one process
  bool least_squares_only = false;  // needs [[residual]] tables (Ceres)
  bool multi_objective = false;     // needs two or more objectives, and finds their front itself
};

// What a back-end must handle in a problem, for the capability check; known before anything
// is built (the study loader counts it from the file).
struct ProblemShape {
  int inequality_constraints = 0;
  int equality_constraints = 0;
  bool infinite_bounds = false;
  bool least_squares = false;  // the objective is a sum of squared residuals
  int objectives = 1;
};

// Every reason a back-end with `caps` cannot solve a problem of `shape` with `options`, one
// sentence each; empty when it can. The one capability check: Solver::Solve refuses the
// first, the study loader lists them all with file:line.
std::vector<std::string> ExplainUnsupported(const SolverCapabilities& caps, const ProblemShape& shape,
                                            const SolverOptions& options);

using EvaluationObserver = std::function<void(const Evaluation&)>;

// RequestInterrupt (evaluators/interrupt.hpp) asks every running solve to stop after its
// current evaluation: runs end with Termination::kInterrupted.

// Evaluates points for a back-end and keeps the record: history, best point, budget,
// the first failure. Back-ends call Evaluate / EvaluateBatch and check stop().
class EvaluationContext {
 public:
  EvaluationContext(const OptimizationProblem& problem, const SolverOptions& options,
                    EvaluationObserver observer);

  const OptimizationProblem& problem() const { return problem_; }
  const SolverOptions& options() const { return options_; }

  // Evaluates and records x; on an exception the evaluation is recorded and rethrown.
  // The returned reference stays valid until Finish.
  const Evaluation& Evaluate(std::span<const double> x, bool for_gradient = false);
  // Also the gradient (problem().has_gradient() must be true).
  const Evaluation& EvaluateWithGradient(std::span<const double> x, PointDerivatives& derivatives);
  // Evaluates the points, concurrently when the problem is thread-safe, and records them
  // in the given order; stops recording at the first failure.
  void EvaluateBatch(const std::vector<Eigen::VectorXd>& xs);

  // Set when the run must end: a failed evaluation, the evaluation budget, the time limit
  // or an interrupt.
  std::optional<Termination> stop() const;
  const std::string& stop_message() const;
  int num_evaluations() const { return static_cast<int>(history_.size()); }
  const Evaluation& evaluation(int index) const { return history_.at(static_cast<std::size_t>(index)); }
  int remaining_evaluations() const;  // INT_MAX when unlimited
  double elapsed_seconds() const;

  // Takes over the record of an inner run (multi-start), re-indexed, in order.
  void Adopt(std::vector<Evaluation> records, int start);

  SolveResult Finish(Termination termination, std::string message);

 private:
  // Completes (index, violation, feasibility), stores, updates best and stop, tells the observer.
  const Evaluation& Record(Evaluation draft);
  // One evaluation under the retry policy; an exception that the failure policy does not
  // turn into a failed value is handed back for the caller to rethrow after recording.
  std::exception_ptr EvaluateWithRetries(const std::function<void(PointValue&)>& evaluate, PointValue& value,
                                         int& attempts) const;
  void UpdateStop();

  const OptimizationProblem& problem_;
  const SolverOptions& options_;
  EvaluationObserver observer_;
  Eigen::VectorXd constraint_lower_, constraint_upper_;
  std::chrono::steady_clock::time_point start_;
  std::deque<Evaluation> history_;  // a deque: records stay put while it grows
  int best_index_ = -1;
  std::optional<Termination> stop_;
  std::string stop_message_;
};

class Solver {
 public:
  virtual ~Solver() = default;
  virtual std::string name() const = 0;
  virtual SolverCapabilities capabilities() const = 0;

  // Throws InvalidProblemError before evaluating anything when the problem or the options
  // do not fit this back-end. An evaluator's exception ends the run with kEvaluatorError
  // (its message kept, the history kept); it never escapes through a C callback.
  SolveResult Solve(const OptimizationProblem& problem, const SolverOptions& options,
                    EvaluationObserver observer = {}) const;

 protected:
  // Runs the back-end; returns via context.Finish(...).
  virtual SolveResult DoSolve(EvaluationContext& context) const = 0;
  // Back-end specific checks, after the generic ones.
  virtual void Validate(const OptimizationProblem&, const SolverOptions&) const {}
};

}  // namespace rehabopt
