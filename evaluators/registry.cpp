#include "evaluators/registry.hpp"

#include "evaluators/cable_robot/cable_evaluators.hpp"
#include "evaluators/exoskeleton/gh_evaluators.hpp"

namespace rehabopt {

Settings EvaluatorSpec::Defaults() const {
  Settings s;
  for (const SettingSpec& spec : settings) s.emplace(spec.name, spec.default_value);
  return s;
}

const std::vector<EvaluatorSpec>& EvaluatorRegistry() {
  static const std::vector<EvaluatorSpec> registry{
      exoskeleton::ManipulabilitySpec(),
      exoskeleton::SingularFlexionAngleSpec(),
      cable_robot::CableGeometrySpec(),
      cable_robot::TensionFeasibilitySpec(),
      cable_robot::CableWorkspaceCoverageSpec(),
      cable_robot::WorkspaceAreaSpec(),
      cable_robot::GaitCableRatesSpec(),
  };
  return registry;
}

const EvaluatorSpec* FindEvaluator(std::string_view name) {
  for (const EvaluatorSpec& e : EvaluatorRegistry()) {
    if (e.name == name) return &e;
  }
  return nullptr;
}

}  // namespace rehabopt
