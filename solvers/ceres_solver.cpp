#include "solvers/ceres_solver.hpp"

#include <ceres/ceres.h>
#include <glog/logging.h>

#include <cmath>
#include <limits>

#include "solvers/point_cache.hpp"

namespace rehabopt {
namespace {

// Applies the study's options to Ceres' own; the error text when one does not fit.
std::string Apply(const std::map<std::string, SolverOptions::OptionValue>& options, ceres::Solver::Options& o) {
  for (const auto& [name, value] : options) {
    const auto* i = std::get_if<std::int64_t>(&value);
    const auto* d = std::get_if<double>(&value);
    const auto* s = std::get_if<std::string>(&value);
    const double number = i ? static_cast<double>(*i) : (d ? *d : std::nan(""));
    if (name == "max_num_iterations" && i) {
      if (*i < 0 || *i > std::numeric_limits<int>::max()) {
        return "max_num_iterations must be an integer from 0 to " + std::to_string(std::numeric_limits<int>::max());
      }
      o.max_num_iterations = static_cast<int>(*i);
    } else if (name == "function_tolerance" && !s) {
      o.function_tolerance = number;
    } else if (name == "gradient_tolerance" && !s) {
      o.gradient_tolerance = number;
    } else if (name == "parameter_tolerance" && !s) {
      o.parameter_tolerance = number;
    } else if (name == "linear_solver_type" && s) {
      if (!ceres::StringToLinearSolverType(*s, &o.linear_solver_type)) return "unknown linear_solver_type '" + *s + "'";
    } else if (name == "trust_region_strategy_type" && s) {
      if (!ceres::StringToTrustRegionStrategyType(*s, &o.trust_region_strategy_type)) {
        return "unknown trust_region_strategy_type '" + *s + "'";
      }
    } else {
      return "ceres takes options max_num_iterations (integer), function_tolerance, gradient_tolerance, "
             "parameter_tolerance (numbers), linear_solver_type, trust_region_strategy_type (strings); not '" +
             name + "' with that value";
    }
  }
  std::string why;
  return o.IsValid(&why) ? "" : why;
}

class Residuals final : public ceres::CostFunction {
 public:
  Residuals(PointCache& cache, int n, int r) : cache_(cache), n_(n) {
    set_num_residuals(r);
    mutable_parameter_block_sizes()->push_back(n);
  }

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    const bool need_jacobian = jacobians != nullptr && jacobians[0] != nullptr;
    if (!cache_.At(parameters[0], n_, need_jacobian)) return false;  // Ceres then shrinks its step
    const auto& r = cache_.residuals();
    std::copy(r.begin(), r.end(), residuals);
    if (need_jacobian) {
      const Eigen::MatrixXd& j = cache_.residual_jacobian();
      for (int k = 0; k < num_residuals(); ++k) {
        for (int i = 0; i < n_; ++i) jacobians[0][k * n_ + i] = j(k, i);  // row-major
      }
    }
    return true;
  }

 private:
  PointCache& cache_;
  int n_;
};

// Stops Ceres when the run must end (budget, abort, an evaluator's exception).
class StopWhenAsked final : public ceres::IterationCallback {
 public:
  explicit StopWhenAsked(const PointCache& cache) : cache_(cache) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary&) override {
    return cache_.must_stop() ? ceres::SOLVER_ABORT : ceres::SOLVER_CONTINUE;
  }

 private:
  const PointCache& cache_;
};

}  // namespace

std::string CheckCeresOptions(const std::map<std::string, SolverOptions::OptionValue>& options) {
  ceres::Solver::Options o;
  return Apply(options, o);
}

void CeresSolver::Validate(const OptimizationProblem& problem, const SolverOptions& options) const {
  if (problem.maximize()) throw InvalidProblemError("ceres: a least-squares objective is minimised");
  const std::string why = CheckCeresOptions(options.backend_options);
  if (!why.empty()) throw InvalidProblemError("ceres: " + why);
}

SolveResult CeresSolver::DoSolve(EvaluationContext& context) const {
  const OptimizationProblem& p = context.problem();
  const SolverOptions& o = context.options();
  const int n = p.num_variables();
  PointCache cache(context);
  StopWhenAsked stop(cache);

  // Ceres reports through glog (e.g. "evaluation failed" as an error); its message is in
  // the result already, so keep the terminal quiet.
  FLAGS_minloglevel = google::GLOG_FATAL;
  ceres::Solver::Options options;
  options.logging_type = ceres::SILENT;
  options.minimizer_progress_to_stdout = false;
  options.linear_solver_type = ceres::DENSE_QR;
  options.num_threads = 1;
  if (o.xtol_rel > 0) options.parameter_tolerance = o.xtol_rel;
  if (o.ftol_rel > 0) options.function_tolerance = o.ftol_rel;
  if (o.max_time_seconds > 0) options.max_solver_time_in_seconds = o.max_time_seconds;
  options.max_num_iterations = 1000;
  options.callbacks.push_back(&stop);
  Apply(o.backend_options, options);  // checked in Validate

  const Eigen::VectorXd x0 = p.initial(), lb = p.lower(), ub = p.upper();
  std::vector<double> x(x0.data(), x0.data() + n);
  ceres::Problem::Options problem_options;
  problem_options.cost_function_ownership = ceres::TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);
  problem.AddResidualBlock(new Residuals(cache, n, p.num_residuals()), nullptr, x.data());
  for (int i = 0; i < n; ++i) {
    if (std::isfinite(lb[i])) problem.SetParameterLowerBound(x.data(), i, lb[i]);
    if (std::isfinite(ub[i])) problem.SetParameterUpperBound(x.data(), i, ub[i]);
  }
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);

  if (cache.error()) std::rethrow_exception(cache.error());
  if (context.stop()) return context.Finish(*context.stop(), context.stop_message());
  const std::string message = "Ceres: " + summary.message;
  switch (summary.termination_type) {
    case ceres::CONVERGENCE:
    case ceres::USER_SUCCESS: return context.Finish(Termination::kConverged, message);
    case ceres::NO_CONVERGENCE:
      return context.Finish(summary.iterations.size() > static_cast<std::size_t>(options.max_num_iterations)
                                ? Termination::kMaxIterations
                                : Termination::kMaxTime,
                            message);
    default: return context.Finish(Termination::kSolverFailure, message);
  }
}

}  // namespace rehabopt
