#include "solvers/point_cache.hpp"

#include <algorithm>

#include "solvers/finite_difference.hpp"

namespace rehabopt {

bool PointCache::At(const double* x, int n, bool need_gradient) {
  const bool same = static_cast<int>(x_.size()) == n && std::equal(x, x + n, x_.begin());
  if (same && valid_ && (has_gradient_ || !need_gradient)) return true;
  if (must_stop() || context_.remaining_evaluations() == 0) return false;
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
    if (!e->value.status.ok()) return false;
    objective_ = e->value.objective;
    constraints_ = e->value.constraints;
    residuals_ = e->value.residuals;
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
