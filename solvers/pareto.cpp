#include "solvers/pareto.hpp"

#include <algorithm>
#include <cassert>
#include <functional>
#include <numeric>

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

std::vector<int> NonDominated(const std::vector<std::vector<double>>& f, const std::vector<bool>& feasible) {
  std::vector<int> order;
  for (int i = 0; i < static_cast<int>(f.size()); ++i) {
    if (feasible[i]) order.push_back(i);
  }
  // Lexicographic order: a point can only be dominated by one before it.
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return f[a] < f[b]; });
  std::vector<int> front;
  for (int i : order) {
    const bool dominated_or_equal = std::any_of(front.begin(), front.end(), [&](int j) {
      return f[j] == f[i] || Dominates(f[j], f[i]);
    });
    if (!dominated_or_equal) front.push_back(i);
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

}  // namespace rehabopt
