#include "solvers/pareto.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <functional>
#include <iterator>
#include <map>
#include <numeric>

#if REHABOPT_HAVE_PAGMO
#include <pagmo/utils/hypervolume.hpp>
#endif

namespace rehabopt {

bool Dominates(const std::vector<double>& a, const std::vector<double>& b) {
  assert(a.size() == b.size());
  bool better = false;
  for (std::size_t k = 0; k < a.size(); ++k) {
    if (a[k] > b[k]) return false;
    if (a[k] < b[k]) better = true;
  }
  return better;
}

namespace {

// Lexicographic order: a point can only be dominated by (or equal to) one before it.
std::vector<int> LexicographicOrder(const std::vector<std::vector<double>>& f, const std::vector<bool>& feasible) {
  std::vector<int> order;
  for (int i = 0; i < static_cast<int>(f.size()); ++i) {
    if (feasible[i]) order.push_back(i);
  }
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return f[a] < f[b]; });
  return order;
}

// Two or three objectives, O(N log N): in lexicographic order, a point is dominated by or
// equal to an earlier one exactly when an earlier point is no worse in the remaining one or
// two objectives. Those earlier points are kept as a staircase: their minima in (f1, f2),
// f1 ascending with f2 descending (for two objectives f2 is 0 throughout).
std::vector<int> FrontBySweep(const std::vector<std::vector<double>>& f, const std::vector<int>& order) {
  const bool three = f[order.front()].size() == 3;
  std::map<double, double> stair;  // f1 -> the least f2 of the points with that f1 or less
  std::vector<int> front;
  for (int i : order) {
    const double a = f[i][1], b = three ? f[i][2] : 0.0;
    auto next = stair.upper_bound(a);  // the first step beyond a
    if (next != stair.begin() && std::prev(next)->second <= b) continue;  // covered: dominated or equal
    front.push_back(i);
    // The new step hides the steps at or beyond a that are no lower.
    auto it = stair.lower_bound(a);
    while (it != stair.end() && it->second >= b) it = stair.erase(it);
    stair[a] = b;
  }
  return front;
}

}  // namespace

std::vector<int> NonDominated(const std::vector<std::vector<double>>& f, const std::vector<bool>& feasible) {
  const std::vector<int> order = LexicographicOrder(f, feasible);
  std::vector<int> front;
  if (!order.empty() && (f[order.front()].size() == 2 || f[order.front()].size() == 3)) {
    front = FrontBySweep(f, order);
  } else {
    for (int i : order) {
      const bool dominated_or_equal = std::any_of(front.begin(), front.end(), [&](int j) {
        return f[j] == f[i] || Dominates(f[j], f[i]);
      });
      if (!dominated_or_equal) front.push_back(i);
    }
  }
  std::sort(front.begin(), front.end());
  return front;
}

std::vector<std::vector<double>> SimplexWeights(int objectives, int divisions) {
  std::vector<std::vector<double>> out;
  for (int k = 0; k < objectives; ++k) {  // the anchors first
    std::vector<double> w(objectives, 0.0);
    w[k] = 1.0;
    out.push_back(w);
  }
  std::vector<int> counts(objectives, 0);
  std::function<void(int, int)> fill = [&](int k, int left) {
    if (k == objectives - 1) {
      counts[k] = left;
      if (std::count(counts.begin(), counts.end(), divisions) == 1) return;  // an anchor
      std::vector<double> w;
      for (int c : counts) w.push_back(static_cast<double>(c) / divisions);
      out.push_back(w);
      return;
    }
    for (int c = left; c >= 0; --c) {
      counts[k] = c;
      fill(k + 1, left - c);
    }
  };
  if (divisions > 0) fill(0, divisions);
  return out;
}

std::optional<double> Hypervolume(const std::vector<std::vector<double>>& front, const std::vector<double>& reference) {
#if REHABOPT_HAVE_PAGMO
  // Undefined for an unbounded front or reference: none, rather than pagmo's exception.
  for (double r : reference) {
    if (!std::isfinite(r)) return std::nullopt;
  }
  std::vector<std::vector<double>> inside;
  for (const auto& f : front) {
    bool below = f.size() == reference.size();
    for (std::size_t k = 0; below && k < f.size(); ++k) below = f[k] < reference[k];
    if (!below) continue;
    for (double v : f) {
      if (!std::isfinite(v)) return std::nullopt;
    }
    inside.push_back(f);
  }
  if (inside.empty()) return 0.0;
  return pagmo::hypervolume(inside, /*verify=*/true).compute(reference);
#else
  (void)front, (void)reference;
  return std::nullopt;
#endif
}

}  // namespace rehabopt
