#include "evaluators/analysis.hpp"

#include "evaluators/cable_robot/cable_analyses.hpp"
#include "evaluators/exoskeleton/arm_analyses.hpp"

namespace rehabopt {

Settings AnalysisSpec::Defaults() const { return DefaultSettings(settings); }

std::unique_ptr<Analysis> AnalysisSpec::Make(const Settings& values) const {
  CheckSettings(settings, values);
  return factory(values);
}

const std::vector<AnalysisSpec>& AnalysisRegistry() {
  static const std::vector<AnalysisSpec> registry{
      exoskeleton::ArmWorkspaceAnalysisSpec(),
      exoskeleton::ArmTrajectoryAnalysisSpec(),
      exoskeleton::MobilityAnalysisSpec(),
      exoskeleton::ShoulderChainAnalysisSpec(),
      exoskeleton::ShoulderWorkspaceAnalysisSpec(),
      cable_robot::GaitAnalysisSpec(),
      cable_robot::WorkspaceAnalysisSpec(),
      cable_robot::OrientationRangeAnalysisSpec(),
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
