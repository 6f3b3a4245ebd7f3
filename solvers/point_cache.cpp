#include "solvers/point_cache.hpp"

#include <algorithm>
#include <cmath>

#include "solvers/finite_difference.hpp"

namespace rehabopt {

bool PointCache::At(const double* x, int n, bool need_gradient) {
  const bool same = static_cast<int>(x_.size()) == n && std::equal(x, x + n, x_.begin());
  if (same && valid_ && (has_gradient_ || !need_gradient)) return ++repeats_ < kMaxRepeats;
  if (must_stop() || context_.remaining_evaluations() == 0) return false;
  repeats_ = 0;
  x_.assign(x, x + n);
  valid_ = false;
  const std::span<const double> xs(x, static_cast<std::size_t>(n));
  try {
    const Evaluation* e;
    if (need_gradient) {
      e = &EvaluateGradient(context_, xs, derivatives_);
    } else {
      e = &context_.Evaluate(xs);
    }
    if (e->value.status.ok()) {
      objective_ = e->value.objective;
      constraints_ = e->value.constraints;
      residuals_ = e->value.residuals;
    } else if (context_.options().on_failure == SolverOptions::OnFailure::kPenalty) {
      // The back-end goes on with a bad objective; the constraints sit on their bounds so
      // that only the penalty steers it away.
      const OptimizationProblem& p = context_.problem();
      const Eigen::VectorXd lo = p.constraint_lower(), hi = p.constraint_upper();
      objective_ = context_.options().failure_penalty;
      constraints_.resize(static_cast<std::size_t>(lo.size()));
      for (Eigen::Index i = 0; i < lo.size(); ++i) constraints_[i] = std::isfinite(lo[i]) ? lo[i] : hi[i];
      residuals_.assign(static_cast<std::size_t>(p.num_residuals()), 0.0);
    } else {
      return false;
    }
  } catch (...) {
    error_ = std::current_exception();
    return false;
  }
  // A gradient whose probes were cut short by a stop is unusable.
  if (need_gradient && context_.stop()) return false;
  valid_ = true;
  has_gradient_ = need_gradient;
  return true;
}

}  // namespace rehabopt
