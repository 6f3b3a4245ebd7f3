#include "evaluators/analysis.hpp"

#include <algorithm>

#include "evaluators/cable_robot/cable_analyses.hpp"
#include "evaluators/cable_robot/spatial_analyses.hpp"
#include "evaluators/exoskeleton/arm_analyses.hpp"

namespace rehabopt {

Settings AnalysisSpec::Defaults() const { return DefaultSettings(settings); }

bool AnalysisSpec::Analyses(std::string_view kind) const {
  return std::find(problem_kinds.begin(), problem_kinds.end(), kind) != problem_kinds.end();
}

std::unique_ptr<Analysis> AnalysisSpec::Make(const Settings& values, const ProblemSpec& problem) const {
  if (!Analyses(problem.kind)) {
    throw std::invalid_argument(name + " analyses " + KindsText(problem_kinds) + ", not " + problem.kind);
  }
  CheckSettings(settings, values);
  return factory(values, problem);
}

std::unique_ptr<Analysis> AnalysisSpec::Make(const Settings& values) const {
  return Make(values, *SmallestProblem(problem_kinds.front()));
}

const std::vector<AnalysisSpec>& AnalysisRegistry() {
  static const std::vector<AnalysisSpec> registry{
      exoskeleton::ArmWorkspaceAnalysisSpec(),
      exoskeleton::ArmTrajectoryAnalysisSpec(),
      exoskeleton::MobilityAnalysisSpec(),
      exoskeleton::FollowTargetsAnalysisSpec(),
      exoskeleton::CompatibilityGainAnalysisSpec(),
      exoskeleton::ShoulderChainAnalysisSpec(),
      exoskeleton::ShoulderWorkspaceAnalysisSpec(),
      cable_robot::GaitAnalysisSpec(),
      cable_robot::WorkspaceAnalysisSpec(),
      cable_robot::OrientationRangeAnalysisSpec(),
      cable_robot::LayoutAnalysisSpec(),
      cable_robot::SpatialWorkspaceAnalysisSpec(),
      cable_robot::SpatialLayoutAnalysisSpec(),
      cable_robot::SpatialGaitAnalysisSpec(),
  };
  return registry;
}

const AnalysisSpec* FindAnalysis(std::string_view name) {
  for (const AnalysisSpec& a : AnalysisRegistry()) {
    if (a.name == name) return &a;
  }
  return nullptr;
}

}  // namespace rehabopt
