#include "evaluators/cable_robot/trajectory.hpp"

#include <string>

#include "evaluators/registry.hpp"

namespace rehabopt::cable_robot {

std::vector<TrajectoryRow> ReadTrajectory(const std::vector<double>& cells, int coordinates, int wrench_columns,
                                          const char* setting) {
  const std::size_t columns = 1 + static_cast<std::size_t>(coordinates + wrench_columns);
  const std::size_t rows = cells.size() / columns;
  const std::string key = setting;
  if (rows < 3) throw SettingError(key, key + ": a trajectory needs at least 3 rows, got " + std::to_string(rows));
  if (rows > kMaxTrajectoryRows) {
    throw SettingError(key, key + ": at most " + std::to_string(kMaxTrajectoryRows) + " rows, got " + std::to_string(rows));
  }
  auto cell = [&](std::size_t r, std::size_t c) { return cells[r * columns + c]; };
  for (std::size_t r = 1; r < rows; ++r) {
    if (!(cell(r, 0) > cell(r - 1, 0))) {
      throw SettingError(key, key + ": data row " + std::to_string(r + 1) + ": t = " + std::to_string(cell(r, 0)) +
                                  " s is not after data row " + std::to_string(r) + "'s " +
                                  std::to_string(cell(r - 1, 0)) + " s (time must increase)");
    }
  }
  std::vector<TrajectoryRow> out(rows);
  for (std::size_t r = 0; r < rows; ++r) {
    // The quadratic through rows a, a + 1, a + 2 (Lagrange), differentiated at row r.
    const std::size_t a = r == 0 ? 0 : (r + 1 == rows ? rows - 3 : r - 1);
    const double t0 = cell(a, 0), t1 = cell(a + 1, 0), t2 = cell(a + 2, 0), t = cell(r, 0);
    TrajectoryRow& row = out[r];
    row.t = t;
    for (int k = 0; k < coordinates; ++k) {
      const std::size_t c = 1 + static_cast<std::size_t>(k);
      const double c0 = cell(a, c) / ((t0 - t1) * (t0 - t2)), c1 = cell(a + 1, c) / ((t1 - t0) * (t1 - t2)),
                   c2 = cell(a + 2, c) / ((t2 - t0) * (t2 - t1));
      row.pose.push_back(cell(r, c));
      row.rate.push_back(c0 * (2 * t - t1 - t2) + c1 * (2 * t - t0 - t2) + c2 * (2 * t - t0 - t1));
      row.acceleration.push_back(2 * (c0 + c1 + c2));
    }
    for (int k = 0; k < wrench_columns; ++k) row.wrench.push_back(cell(r, 1 + static_cast<std::size_t>(coordinates + k)));
  }
  return out;
}

std::vector<OutputSpec> TrajectoryOutputs(bool with_accelerations) {
  std::vector<OutputSpec> out{
      {"margin", Quantity::kForce,
       "smallest tension margin along the trajectory under each pose's wrench (negative: some pose infeasible)"},
      {"feasible", Quantity::kDimensionless, "share of the poses that are wrench-feasible"},
      {"interference_free", Quantity::kDimensionless, "share of the poses free of interference"},
      {"min_clearance", Quantity::kLength, "least clearance along the trajectory (0 when no pair is measured)"},
      {"max_penetration", Quantity::kLength, "greatest length of a cable inside the platform's body"},
      {"peak_speed", Quantity::kSpeed, "largest |cable speed| along the trajectory"}};
  if (with_accelerations) {
    out.push_back({"peak_acceleration", Quantity::kAcceleration, "largest |cable acceleration| along the trajectory"});
  }
  out.push_back({"speed_reserve", Quantity::kSpeed, "max_cable_speed less peak_speed (negative: a motor too slow)"});
  if (with_accelerations) {
    out.push_back({"acceleration_reserve", Quantity::kAcceleration, "max_cable_acceleration less peak_acceleration"});
  }
  out.push_back({"peak_tension", Quantity::kForce, "largest tension of the distribution along the trajectory"});
  return out;
}

}  // namespace rehabopt::cable_robot
