#pragma once
// A trajectory file's rows for the trajectory evaluators: each row's time, pose coordinates
// and wrench, and the pose's first and second time derivatives from the quadratic through
// the row and its neighbours (at the first and last rows, through the first or last three):
// second order in the time step for the rates and in the middle, first order for the second
// derivatives at the ends.
#include <vector>

#include "evaluators/evaluator.hpp"

namespace rehabopt::cable_robot {

struct TrajectoryRow {
  double t = 0;
  std::vector<double> pose, rate, acceleration, wrench;
};

// The rows of `cells` (row-major: t, `coordinates` pose columns, `wrench_columns` wrench
// columns per row). Throws SettingError for `setting` naming the data row where time does
// not increase, for fewer than 3 rows and for more than kMaxTrajectoryRows.
inline constexpr std::size_t kMaxTrajectoryRows = 100000;
std::vector<TrajectoryRow> ReadTrajectory(const std::vector<double>& cells, int coordinates, int wrench_columns,
                                          const char* setting);

// The trajectory evaluators' outputs: margin, feasible, interference_free, min_clearance,
// max_penetration, peak_speed, [peak_acceleration], speed_reserve, [acceleration_reserve],
// peak_tension (the bracketed ones `with_accelerations`).
std::vector<OutputSpec> TrajectoryOutputs(bool with_accelerations);

}  // namespace rehabopt::cable_robot
