#include "evaluators/registry.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "evaluators/cable_robot/cable_evaluators.hpp"
#include "evaluators/cable_robot/spatial_evaluators.hpp"
#include "evaluators/exoskeleton/arm_evaluators.hpp"
#include "evaluators/exoskeleton/compatibility.hpp"
#include "evaluators/exoskeleton/gh_evaluators.hpp"

namespace rehabopt {

double SettingLimit(Quantity q) {
  switch (q) {
    case Quantity::kDimensionless: return 1e9;
    case Quantity::kAngle: return 4 * 3.14159265358979323846;  // two turns either way
    case Quantity::kLength: return 100.0;
    case Quantity::kArea: return 1e4;
    case Quantity::kVolume: return 1e6;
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

namespace {
// A number as a study would write it, in the setting's display unit.
std::string Shown(double si, const Unit& u) {
  std::ostringstream os;
  os.precision(12);
  os << si / u.to_si;
  return os.str();
}

// " deg", " mm", or "" for a dimensionless setting.
std::string UnitText(const Unit& u) {
  std::string text;
  if (!u.suffix.empty()) text.append(" ").append(u.suffix);
  return text;
}
}  // namespace

SettingSpec NumberSetting(std::string name, Quantity q, double value, std::string description, double lower,
                          double upper) {
  return {std::move(name), q, {value}, std::move(description), SettingType::kNumber, lower, upper, {}, {}, false, {}};
}

SettingSpec CountSetting(std::string name, double value, double lower, std::string description, double upper) {
  return {std::move(name), Quantity::kDimensionless, {value}, std::move(description), SettingType::kWhole, lower, upper, {}, {}, false, {}};
}

SettingSpec SeedSetting(std::string description) {
  return {"seed", Quantity::kDimensionless, {1}, std::move(description), SettingType::kWhole, 0, kMaxSeedSetting, {}, {}, false, {}};
}

SettingSpec IntervalSetting(std::string name, Quantity q, double lower_value, double upper_value, std::string description,
                            double lower, double upper) {
  return {std::move(name), q, {lower_value, upper_value}, std::move(description), SettingType::kInterval, lower, upper, {}, {}, false, {}};
}

SettingSpec NumbersSetting(std::string name, Quantity q, std::vector<double> values, std::string description,
                           double lower, double upper) {
  return {std::move(name), q, std::move(values), std::move(description), SettingType::kNumbers, lower, upper, {}, {}, false, {}};
}

SettingSpec ListSetting(std::string name, Quantity q, std::vector<double> values, std::string description, double lower,
                        double upper) {
  return {std::move(name), q, std::move(values), std::move(description), SettingType::kList, lower, upper, {}, {}, false, {}};
}

std::vector<SettingSpec> MonteCarloSettings(double samples, std::string samples_description) {
  return {CountSetting("samples", samples, 1, std::move(samples_description)),
          SeedSetting("seed of the samples, the same for every design (common random numbers)")};
}

SettingSpec TableSetting(std::string name, std::vector<TableColumn> columns, std::string description) {
  SettingSpec spec{std::move(name), Quantity::kDimensionless, {}, std::move(description), SettingType::kTable, -kUnbounded, kUnbounded, {}, {}, false, {}};
  spec.columns = std::move(columns);
  return spec;
}

SettingSpec ChoiceSetting(std::string name, std::vector<std::string> choices, std::size_t default_index,
                          std::string description) {
  SettingSpec spec{std::move(name), Quantity::kDimensionless, {static_cast<double>(default_index)}, std::move(description),
                   SettingType::kChoice, 0, static_cast<double>(choices.size()) - 1, {}, {}, false, {}};
  spec.choices = std::move(choices);
  return spec;
}

std::vector<SettingSpec> Requirements(std::vector<SettingSpec> specs) {
  for (SettingSpec& spec : specs) spec.requirement = true;
  return specs;
}

SettingSpec Formerly(std::string old_name, SettingSpec spec) {
  spec.formerly = std::move(old_name);
  return spec;
}

std::vector<SettingSpec> JoinSettings(std::vector<SettingSpec> a, const std::vector<SettingSpec>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

std::string ChoicesText(const SettingSpec& spec) {
  std::string text;
  for (const std::string& c : spec.choices) text += (text.empty() ? "\"" : ", \"") + c + "\"";
  return text;
}

std::string SettingProblem(const SettingSpec& spec, const std::vector<double>& values) {
  return SettingProblem(spec, values, DisplayUnit(spec.quantity));
}

std::string SettingProblem(const SettingSpec& spec, const std::vector<double>& values, const Unit& u) {
  const std::string unit = UnitText(u);
  const std::string& n = spec.name;
  switch (spec.type) {
    case SettingType::kNumber:
    case SettingType::kWhole:
      if (values.size() != 1) return n + " must be one number, got " + std::to_string(values.size());
      break;
    case SettingType::kChoice:
      if (values.size() != 1 || !(values[0] >= 0 && values[0] < static_cast<double>(spec.choices.size())) ||
          values[0] != std::floor(values[0])) {
        return n + " must be one of " + ChoicesText(spec);
      }
      return "";
    case SettingType::kInterval:
      if (values.size() != 2) return n + " must be [lower, upper], got " + std::to_string(values.size()) + " numbers";
      break;
    case SettingType::kNumbers:
      if (values.size() != spec.default_value.size()) {
        return n + " must be " + std::to_string(spec.default_value.size()) + " numbers, got " + std::to_string(values.size());
      }
      break;
    case SettingType::kList:
      if (values.empty() || values.size() > kMaxListSetting) {
        return n + " must be 1 to " + std::to_string(kMaxListSetting) + " numbers, got " + std::to_string(values.size());
      }
      break;
    case SettingType::kTable: {
      const std::size_t width = spec.columns.size();
      if (width == 0 || values.size() % width != 0 || values.size() / width > kMaxTableSettingRows) {
        return n + " must be rows of " + std::to_string(width) + " numbers, at most " + std::to_string(kMaxTableSettingRows) +
               ", got " + std::to_string(values.size()) + " numbers";
      }
      for (std::size_t i = 0; i < values.size(); ++i) {
        const TableColumn& c = spec.columns[i % width];
        const double v = values[i];
        if (c.absent && v == *c.absent) continue;  // what a file without the column gives
        if (!(v >= c.lower && v <= c.upper) || (c.whole && v != std::floor(v))) {
          const Unit cu = DisplayUnit(c.quantity);
          return n + " row " + std::to_string(i / width + 1) + ": " + WithUnit(c.name, cu) + " must be within [" +
                 Shown(c.lower, cu) + ", " + Shown(c.upper, cu) + "], got " + Shown(v, cu);
        }
      }
      return "";
    }
  }
  const double lo = std::max(spec.lower, -SettingLimit(spec.quantity)), hi = std::min(spec.upper, SettingLimit(spec.quantity));
  for (const double v : values) {
    if (spec.type == SettingType::kWhole && !(v >= lo && v <= hi && v == std::floor(v))) {
      return n + " must be a whole number from " + Shown(lo, u) + " to " + Shown(hi, u) + ", got " + Shown(v, u);
    }
    if (!(v >= lo && v <= hi)) {
      return n + " must be within [" + Shown(lo, u) + ", " + Shown(hi, u) + "]" + unit + ", got " + Shown(v, u);
    }
  }
  if (spec.type == SettingType::kInterval && !(values[0] <= values[1])) {
    return n + " must be [lower, upper] with lower <= upper, got [" + Shown(values[0], u) + ", " + Shown(values[1], u) + "]";
  }
  return "";
}

void CheckSettings(const std::vector<SettingSpec>& specs, const Settings& settings) {
  for (const SettingSpec& spec : specs) {
    const auto it = settings.find(spec.name);
    if (it == settings.end()) throw SettingError(spec.name, spec.name + " is missing");
    if (const std::string why = SettingProblem(spec, it->second); !why.empty()) throw SettingError(spec.name, why);
  }
}

std::string SettingSummary(const SettingSpec& spec) {
  const Unit u = DisplayUnit(spec.quantity);
  const std::string unit = UnitText(u);
  std::string text;
  switch (spec.type) {
    case SettingType::kChoice:
      return "one of " + ChoicesText(spec) + ", default \"" + spec.choices[static_cast<std::size_t>(spec.default_value[0])] + "\"";
    case SettingType::kNumber: text = "number"; break;
    case SettingType::kWhole: text = "whole number"; break;
    case SettingType::kInterval: text = "[lower, upper]"; break;
    case SettingType::kNumbers: text = std::to_string(spec.default_value.size()) + " numbers"; break;
    case SettingType::kList: text = "list of 1 to " + std::to_string(kMaxListSetting) + " numbers"; break;
    case SettingType::kTable: {
      text = "CSV file of 1 to " + std::to_string(kMaxTableSettingRows) + " rows, default none, columns";
      for (const TableColumn& c : spec.columns) {
        const Unit cu = DisplayUnit(c.quantity);
        text += ' ';
        text += WithUnit(c.name, cu);
        text += " [";
        text += Shown(c.lower, cu);
        text += ", ";
        text += Shown(c.upper, cu);
        text += ']';
        if (c.absent) text += std::string(" (optional, ").append(Shown(*c.absent, cu)).append(")");
        if (&c != &spec.columns.back()) text += ',';
      }
      return text;
    }
  }
  text += unit.empty() ? "" : "," + unit;
  text += ", default ";
  std::string shown;
  for (const double v : spec.default_value) shown += (shown.empty() ? "" : ", ") + Shown(v, u);
  text += spec.default_value.size() == 1 && spec.type != SettingType::kList ? shown : "[" + shown + "]";
  const double lo = std::max(spec.lower, -SettingLimit(spec.quantity)), hi = std::min(spec.upper, SettingLimit(spec.quantity));
  const bool single = spec.type == SettingType::kNumber || spec.type == SettingType::kWhole;
  text += (single ? ", range " : ", each value ") + Shown(lo, u) + " to " + Shown(hi, u);
  return text;
}

long long WholeValue(const Settings& s, const std::string& name) { return static_cast<long long>(s.at(name).at(0)); }

Settings DefaultSettings(const std::vector<SettingSpec>& specs) {
  Settings s;
  for (const SettingSpec& spec : specs) s.emplace(spec.name, spec.default_value);
  return s;
}

Settings EvaluatorSpec::Defaults() const { return DefaultSettings(settings); }

bool EvaluatorSpec::Evaluates(std::string_view kind) const {
  return std::find(problem_kinds.begin(), problem_kinds.end(), kind) != problem_kinds.end();
}

std::unique_ptr<Evaluator> EvaluatorSpec::Make(const Settings& values, const ProblemSpec& problem) const {
  if (!Evaluates(problem.kind)) {
    throw std::invalid_argument(name + " evaluates " + KindsText(problem_kinds) + ", not " + problem.kind);
  }
  CheckSettings(settings, values);
  return factory(values, problem);
}

std::unique_ptr<Evaluator> EvaluatorSpec::Make(const Settings& values) const {
  return Make(values, *SmallestProblem(problem_kinds.front()));
}

std::string KindsText(const std::vector<std::string>& kinds) {
  std::string text;
  for (std::size_t i = 0; i < kinds.size(); ++i) {
    if (i > 0) text += i + 1 == kinds.size() ? " or " : ", ";
    text += kinds[i];
  }
  return text;
}

const std::vector<EvaluatorSpec>& EvaluatorRegistry() {
  static const std::vector<EvaluatorSpec> registry{
      exoskeleton::ManipulabilitySpec(),
      exoskeleton::SingularFlexionAngleSpec(),
      exoskeleton::WorkspaceCoverageSpec(),
      exoskeleton::CompatibilitySpec(),
      exoskeleton::MechanismSizeSpec(),
      cable_robot::CableGeometrySpec(),
      cable_robot::TensionFeasibilitySpec(),
      cable_robot::CableWorkspaceCoverageSpec(),
      cable_robot::CableInterferenceSpec(),
      cable_robot::WorkspaceAreaSpec(),
      cable_robot::GaitCableRatesSpec(),
      cable_robot::CableTrajectorySpec(),
      cable_robot::SpatialFrameSpec(),
      cable_robot::SpatialWorkspaceSpec(),
      cable_robot::SpatialInterferenceSpec(),
      cable_robot::SpatialTrajectorySpec(),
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
