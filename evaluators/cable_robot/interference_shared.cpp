#include "evaluators/cable_robot/interference_shared.hpp"

#include "evaluators/registry.hpp"

namespace rehabopt::cable_robot {

void InterferenceTally::Add(const InterferenceTally& t) {
  poses += t.poses, interfering += t.interfering, cables += t.cables, platform += t.platform, obstacle += t.obstacle;
  free_and_feasible += t.free_and_feasible, smooth += t.smooth, clearance = std::min(clearance, t.clearance);
  penetration = std::max(penetration, t.penetration);
}

void InterferenceTally::Write(std::span<double> out) const {
  const double n = static_cast<double>(poses);
  auto share = [&](long long k) { return k / n; };
  auto se = [&](long long k) { return std::sqrt(share(k) * (1 - share(k)) / n); };
  out[0] = share(interfering), out[1] = se(interfering);
  out[2] = share(cables), out[3] = share(platform), out[4] = share(obstacle);
  out[5] = std::isfinite(clearance) ? clearance : 0.0;
  out[6] = penetration;
  out[7] = smooth / n;
  out[8] = share(free_and_feasible), out[9] = se(free_and_feasible);
}

std::vector<OutputSpec> InterferenceOutputs(const std::string& poses, const std::string& pairs) {
  return {{"interfering", Quantity::kDimensionless,
           "share of " + poses + " where " + pairs + " come within min_clearance, a cable runs through the platform, or "
           "a cable or the platform comes within it of an obstacle"},
          {"standard_error", Quantity::kDimensionless, "Monte-Carlo standard error of interfering"},
          {"cable_cable", Quantity::kDimensionless, "share of the poses where " + pairs + " interfere"},
          {"cable_platform", Quantity::kDimensionless, "share of the poses where a cable runs through the platform's body"},
          {"obstacle", Quantity::kDimensionless, "share of the poses where a cable or the platform touches an obstacle"},
          {"min_clearance", Quantity::kLength,
           "least clearance over the poses and the pairs of cables, and of cables or the platform with obstacles "
           "(negative: overlapping; 0 when no pair is measured)"},
          {"max_penetration", Quantity::kLength,
           "greatest length of a cable inside the platform's body over the poses (0: none runs through it)"},
          {"smooth", Quantity::kDimensionless,
           "mean over the poses of a sigmoid of the least clearance's margin over min_clearance, times 2 sigmoid(-"
           "penetration), both of width smooth_length"},
          {"free_and_feasible", Quantity::kDimensionless,
           "share of the poses that are interference-free and wrench-feasible under the load box"},
          {"free_and_feasible_se", Quantity::kDimensionless, "Monte-Carlo standard error of free_and_feasible"}};
}

void AddPoseInterference(AnalysisOutput& out, const std::string& name, int interfering, double clearance,
                         double penetration) {
  out.values.emplace_back(name + "interfering_cables", interfering);
  if (std::isfinite(clearance)) out.values.emplace_back(name + "min_clearance_mm", clearance * 1e3);
  out.values.emplace_back(name + "max_penetration_mm", penetration * 1e3);
}

std::vector<std::vector<const double*>> ObstacleRows(const std::vector<double>& cells, std::size_t width,
                                                     std::size_t first_shared, const std::string& shared,
                                                     std::size_t max_obstacles, std::size_t max_points) {
  std::vector<std::vector<const double*>> out;
  auto number = [](double v) { return std::to_string(static_cast<long long>(v)); };
  for (std::size_t r = 0; r + width <= cells.size(); r += width) {
    const double* row = cells.data() + r;
    const std::string at = " (row " + std::to_string(r / width + 1) + ")";
    if (out.empty() || row[0] != out.back().front()[0]) {
      for (const auto& o : out) {
        if (o.front()[0] == row[0]) {
          throw SettingError("obstacles_file", "obstacle " + number(row[0]) + ": its rows must be consecutive" + at);
        }
      }
      if (out.size() == max_obstacles) {
        throw SettingError("obstacles_file", "more than " + std::to_string(max_obstacles) + " obstacles");
      }
      out.emplace_back();
    } else {
      for (std::size_t c = first_shared; c < width; ++c) {
        if (row[c] != out.back().front()[c]) {
          throw SettingError("obstacles_file", "obstacle " + number(row[0]) +
                                                   ": every row of an obstacle gives the same " + shared + at);
        }
      }
    }
    if (out.back().size() == max_points) {
      throw SettingError("obstacles_file", "an obstacle of more than " + std::to_string(max_points) + " points");
    }
    out.back().push_back(row);
  }
  return out;
}

}  // namespace rehabopt::cable_robot
