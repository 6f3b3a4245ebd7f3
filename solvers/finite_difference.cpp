#include "solvers/finite_difference.hpp"

#include <cmath>
#include <limits>

namespace rehabopt {

const Evaluation& EvaluateGradient(EvaluationContext& context, std::span<const double> x, PointDerivatives& d) {
  const OptimizationProblem& p = context.problem();
  d.Resize(static_cast<int>(x.size()), p.num_constraints(), p.num_residuals());
  if (p.has_gradient()) return context.EvaluateWithGradient(x, d);

  const Evaluation& base = context.Evaluate(x);
  if (context.stop()) return base;
  const bool central = context.options().finite_difference == SolverOptions::FiniteDifference::kCentral;
  const double eps = std::numeric_limits<double>::epsilon();
  const double rel = central ? std::cbrt(eps) : std::sqrt(eps);
  const Eigen::VectorXd lb = p.lower(), ub = p.upper();
  const int m = static_cast<int>(base.value.constraints.size());
  const int r = static_cast<int>(base.value.residuals.size());
  std::vector<double> probe(x.begin(), x.end());

  auto eval_at = [&](int i, double xi) -> const Evaluation* {
    probe[i] = xi;
    const Evaluation& e = context.Evaluate(probe, true);
    probe[i] = x[i];
    return e.value.status.ok() ? &e : nullptr;
  };
  for (int i = 0; i < static_cast<int>(x.size()); ++i) {
    // Step relative to the variable's magnitude or, near zero, to its range.
    const double range = ub[i] - lb[i];
    const double scale = std::isfinite(range) && range > 0 ? std::min(range, 1.0) : 1.0;
    const double h = rel * std::max(std::abs(x[i]), scale);
    const bool fits_up = x[i] + h <= ub[i], fits_down = x[i] - h >= lb[i];
    const Evaluation *hi = nullptr, *lo = nullptr;
    double span;
    if (central && fits_up && fits_down) {
      hi = eval_at(i, x[i] + h);
      if (hi && !context.stop()) lo = eval_at(i, x[i] - h);
      span = 2 * h;
    } else if (fits_up) {
      hi = eval_at(i, x[i] + h), lo = &base, span = h;
    } else {
      hi = &base, lo = eval_at(i, x[i] - h), span = h;
    }
    if (!hi || !lo) return base;  // a probe failed: context.stop() says why
    d.objective[i] = (hi->value.objective - lo->value.objective) / span;
    for (int k = 0; k < m; ++k) d.constraints(k, i) = (hi->value.constraints[k] - lo->value.constraints[k]) / span;
    for (int k = 0; k < r; ++k) d.residuals(k, i) = (hi->value.residuals[k] - lo->value.residuals[k]) / span;
    if (context.stop() && i + 1 < static_cast<int>(x.size())) return base;
  }
  return base;
}

}  // namespace rehabopt
