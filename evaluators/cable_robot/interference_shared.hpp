#pragma once
// What the planar and the spatial interference evaluators share: the tally of one chunk of
// Monte-Carlo poses and the ten outputs made from it, and the grouping of obstacles_file's
// rows into obstacles.
#include <algorithm>
#include <cmath>
#include <span>
#include <string>
#include <vector>

#include "evaluators/analysis.hpp"
#include "evaluators/evaluator.hpp"
#include "evaluators/sigmoid.hpp"

namespace rehabopt::cable_robot {

// One chunk's poses (summed in chunk order: the same for any thread count).
struct InterferenceTally {
  long long poses = 0, interfering = 0, cables = 0, platform = 0, obstacle = 0, free_and_feasible = 0;
  double smooth = 0, clearance = INFINITY, penetration = 0;

  // A pose outside the frame: neither free nor feasible, nothing to measure.
  void CountOutside() { ++poses, ++interfering; }
  // A pose: what interferes there (below min_clearance), its least clearance and greatest
  // penetration, and `feasible()` (asked only when nothing interferes).
  template <typename Feasible>
  void Count(bool cables_meet, bool through_platform, bool on_obstacle, double least, double inside, double min_clearance,
             double width, Feasible feasible) {
    ++poses;
    const bool interferes = cables_meet || through_platform || on_obstacle;
    interfering += interferes, cables += cables_meet, platform += through_platform, obstacle += on_obstacle;
    smooth += (std::isfinite(least) ? Sigmoid((least - min_clearance) / width) : 1.0) * 2 * Sigmoid(-inside / width);
    clearance = std::min(clearance, least);
    penetration = std::max(penetration, inside);
    free_and_feasible += !interferes && feasible();
  }
  void Add(const InterferenceTally& t);
  // The outputs of InterferenceOutputs, in order.
  void Write(std::span<double> out) const;
};

// A layout analysis's values for one pose (names starting `name`): how many cables interfere,
// the least clearance (when a pair was measured) and the greatest penetration, in mm.
void AddPoseInterference(AnalysisOutput& out, const std::string& name, int interfering, double clearance,
                         double penetration);

// interfering, standard_error, cable_cable, cable_platform, obstacle, min_clearance,
// max_penetration, smooth, free_and_feasible, free_and_feasible_se; `poses` says which poses
// (the region's, the pose box's), `pairs` which cables may not meet.
std::vector<OutputSpec> InterferenceOutputs(const std::string& poses, const std::string& pairs);

// obstacles_file's rows (`width` cells each, the obstacle's number first) grouped by obstacle,
// each row as a pointer to its cells. Refused by name (SettingError for obstacles_file): an
// obstacle's rows apart, cells from `first_shared` on (what `shared` names) that differ
// between its rows, more than max_obstacles obstacles or max_points rows in one.
std::vector<std::vector<const double*>> ObstacleRows(const std::vector<double>& cells, std::size_t width,
                                                     std::size_t first_shared, const std::string& shared,
                                                     std::size_t max_obstacles, std::size_t max_points);

}  // namespace rehabopt::cable_robot
