#include "evaluators/registry.hpp"

#include <cmath>

#include "evaluators/cable_robot/cable_evaluators.hpp"
#include "evaluators/exoskeleton/arm_evaluators.hpp"
#include "evaluators/exoskeleton/gh_evaluators.hpp"

namespace rehabopt {

double SettingLimit(Quantity q) {
  switch (q) {
    case Quantity::kDimensionless: return 1e9;
    case Quantity::kAngle: return 4 * 3.14159265358979323846;  // two turns either way
    case Quantity::kLength: return 100.0;
    case Quantity::kArea: return 1e4;
    case Quantity::kForce: return 1e6;
    case Quantity::kTorque: return 1e5;
    case Quantity::kMass: return 1e4;
    case Quantity::kInertia: return 1e4;
    case Quantity::kSpeed: return 100.0;
    case Quantity::kAcceleration: return 1e4;
    case Quantity::kAngularSpeed: return 1e3;
    case Quantity::kAngularAcceleration: return 1e5;
    case Quantity::kTime: return 1e5;
  }
  return 0.0;
}

void RequireIntervalSetting(const Settings& s, const std::string& name) {
  const auto& v = s.at(name);
  if (!(v.size() == 2 && v[0] <= v[1])) throw SettingError(name, name + " must be [lower, upper] with lower <= upper");
}

int WholeSetting(const Settings& s, const std::string& name, int min_value) {
  const double v = s.at(name).at(0);
  if (!(v >= min_value && v == std::floor(v) && v <= 1e8)) {
    throw SettingError(name, name + " must be a whole number >= " + std::to_string(min_value));
  }
  return static_cast<int>(v);
}

Settings EvaluatorSpec::Defaults() const {
  Settings s;
  for (const SettingSpec& spec : settings) s.emplace(spec.name, spec.default_value);
  return s;
}

const std::vector<EvaluatorSpec>& EvaluatorRegistry() {
  static const std::vector<EvaluatorSpec> registry{
      exoskeleton::ManipulabilitySpec(),
      exoskeleton::SingularFlexionAngleSpec(),
      exoskeleton::WorkspaceCoverageSpec(),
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
