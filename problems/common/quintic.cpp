#include "problems/common/quintic.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace rehabopt {

QuinticSegment::QuinticSegment(QuinticState s, QuinticState e, double T) : duration_(T) {
  if (!(T > 0 && std::isfinite(T))) throw std::invalid_argument("a quintic segment needs a duration > 0");
  const double h = e.position - s.position;  // theta_lim of Eq. 20 (an angle difference)
  const double T2 = T * T, T3 = T2 * T;
  c_[0] = s.position;
  c_[1] = s.velocity;
  c_[2] = s.acceleration / 2;
  c_[3] = (20 * h - (8 * e.velocity + 12 * s.velocity) * T - (3 * s.acceleration - e.acceleration) * T2) / (2 * T3);
  c_[4] = ((14 * e.velocity + 16 * s.velocity) * T - 30 * h + (3 * s.acceleration - 2 * e.acceleration) * T2) /
          (2 * T3 * T);
  c_[5] = (12 * h - 6 * (e.velocity + s.velocity) * T - (s.acceleration - e.acceleration) * T2) / (2 * T3 * T2);
}

QuinticState QuinticSegment::At(double t) const {
  t = std::clamp(t, 0.0, duration_);
  const auto& c = c_;
  return {((((c[5] * t + c[4]) * t + c[3]) * t + c[2]) * t + c[1]) * t + c[0],
          (((5 * c[5] * t + 4 * c[4]) * t + 3 * c[3]) * t + 2 * c[2]) * t + c[1],
          ((20 * c[5] * t + 12 * c[4]) * t + 6 * c[3]) * t + 2 * c[2]};
}

QuinticPath::QuinticPath(std::vector<double> times, std::vector<double> q, double v0, double v1, double a0, double a1)
    : times_(std::move(times)) {
  const std::size_t n = times_.size();
  if (n < 2 || q.size() != n) throw std::invalid_argument("a path needs two or more knots, each with a time and a position");
  for (std::size_t k = 1; k < n; ++k) {
    if (!(times_[k] > times_[k - 1])) {
      throw std::invalid_argument("knot times must increase: knot " + std::to_string(k) + " is not after knot " +
                                  std::to_string(k - 1));
    }
  }
  std::vector<double> v(n, 0.0), a(n, 0.0);
  v.front() = v0, v.back() = v1, a.front() = a0, a.back() = a1;
  for (std::size_t k = 1; k + 1 < n; ++k) {
    const double before = (q[k] - q[k - 1]) / (times_[k] - times_[k - 1]);
    const double after = (q[k + 1] - q[k]) / (times_[k + 1] - times_[k]);
    v[k] = before * after > 0 ? 0.5 * (before + after) : 0.0;
  }
  for (std::size_t k = 0; k + 1 < n; ++k) {
    segments_.emplace_back(QuinticState{q[k], v[k], a[k]}, QuinticState{q[k + 1], v[k + 1], a[k + 1]},
                           times_[k + 1] - times_[k]);
  }
}

QuinticState QuinticPath::At(double t) const {
  const auto it = std::upper_bound(times_.begin(), times_.end() - 1, t);
  const std::size_t k = it == times_.begin() ? 0 : static_cast<std::size_t>(it - times_.begin()) - 1;
  return segments_[std::min(k, segments_.size() - 1)].At(t - times_[std::min(k, segments_.size() - 1)]);
}

}  // namespace rehabopt
