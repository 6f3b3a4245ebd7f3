#pragma once
// Pareto tools over objective vectors in which every component is minimised (negate the
// ones to maximise first).
#include <optional>
#include <vector>

namespace rehabopt {

// a is no worse than b in every objective and better in one.
bool Dominates(const std::vector<double>& a, const std::vector<double>& b);

// Indices (ascending) of the feasible points that no other feasible point dominates; of
// equal points the first is kept. O(N log N) for two or three objectives (a sorted sweep
// with a staircase), O(N log N + N F) for more, with a front of size F.
std::vector<int> NonDominated(const std::vector<std::vector<double>>& objectives, const std::vector<bool>& feasible);

// The hypervolume dominated by `front` (minimised objectives) up to `reference`, computed
// by pagmo's hypervolume utilities; points not strictly better than the reference in every
// objective add nothing. None when this build has no pagmo, or for a non-finite value.
std::optional<double> Hypervolume(const std::vector<std::vector<double>>& front, const std::vector<double>& reference);

// Every weight vector with `objectives` components in {0, 1/d, ..., 1} summing to 1
// (a simplex lattice), the pure single-objective weights first.
std::vector<std::vector<double>> SimplexWeights(int objectives, int divisions);

}  // namespace rehabopt
