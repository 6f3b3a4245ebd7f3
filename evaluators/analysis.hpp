#pragma once
// Analyses: what a study reports about one design beyond scalar metrics -- tables written
// as CSV (a gait's cable rates, workspace samples) and named values. Like evaluators they
// are built from settings and run on a problem's parameter vector (SI); unlike them they
// speak display units, since their output is for people.
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "evaluators/registry.hpp"

namespace rehabopt {

// A table the report draws by its columns: x_mm, y_mm (and z_mm) a point cloud; t_s first a
// trajectory; exactly pose, part, item, x0_mm, y0_mm, x1_mm, y1_mm, radius_mm, interfering a
// drawing of a planar robot ("Robot layout", a top view), and with z0_mm after y0_mm and
// z1_mm after y1_mm of a spatial one (three projections and an oblique view): one segment
// per row, the parts numbered 1 frame, 2 cables, 3 platform, 4 obstacles, a segment of
// equal ends and a radius > 0 a disc (a sphere).
// The parts of a drawing table, its `part` column.
namespace drawing {
inline constexpr double kFrame = 1, kCable = 2, kPlatform = 3, kObstacle = 4;
}

struct AnalysisTable {
  std::string name;                  // part of the CSV file name
  std::vector<std::string> columns;  // with units: "t_s", "l1_mm", "paper" (0/1)
  std::vector<std::vector<double>> rows;
};

struct AnalysisOutput {
  std::vector<std::pair<std::string, double>> values;  // names with units
  std::vector<AnalysisTable> tables;
};

class Analysis {
 public:
  virtual ~Analysis() = default;
  // Throws std::invalid_argument when the parameters describe no valid robot.
  virtual AnalysisOutput Run(std::span<const double> params) const = 0;
  // As Evaluator::CheckDesign: throws SettingError for a setting the design `params` cannot
  // carry; the study loader calls it at the design's start. Nothing by default.
  virtual void CheckDesign(std::span<const double> /*params*/) const {}
};

// The most rows an analysis may tabulate (a sample or a node each): what it keeps in memory
// and writes to its CSV stays bounded.
inline constexpr double kMaxTableRows = 1e6;

struct AnalysisSpec {
  std::string name;
  std::string description;
  std::vector<std::string> problem_kinds;  // the problem kinds it analyses
  std::vector<SettingSpec> settings;
  // The analysis of a problem (one of problem_kinds), from checked settings.
  std::function<std::unique_ptr<Analysis>(const Settings&, const ProblemSpec&)> factory;

  bool Analyses(std::string_view kind) const;
  Settings Defaults() const;
  // CheckSettings, then the factory; throws std::invalid_argument for a problem of another kind.
  std::unique_ptr<Analysis> Make(const Settings& settings, const ProblemSpec& problem) const;
  // For the first of problem_kinds at its smallest shape (SmallestProblem).
  std::unique_ptr<Analysis> Make(const Settings& settings) const;
};

const std::vector<AnalysisSpec>& AnalysisRegistry();
const AnalysisSpec* FindAnalysis(std::string_view name);

}  // namespace rehabopt
