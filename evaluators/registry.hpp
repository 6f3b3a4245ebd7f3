#pragma once
// The evaluators a study can name, the settings each accepts and how to build one.
#include <functional>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "evaluators/evaluator.hpp"

namespace rehabopt {

// Setting values in SI; every setting is a fixed-size vector of numbers.
using Settings = std::map<std::string, std::vector<double>, std::less<>>;

struct SettingSpec {
  std::string name;  // without unit suffix
  Quantity quantity;
  std::vector<double> default_value;  // SI; its size is the size the setting must have
  std::string description;
  bool any_size = false;  // a list of one or more values instead
};

// Thrown by a factory for a setting value it cannot accept; names the setting so that the
// study loader can point at its line.
class SettingError : public std::invalid_argument {
 public:
  SettingError(std::string setting, const std::string& what)
      : std::invalid_argument(what), setting_(std::move(setting)) {}
  const std::string& setting() const { return setting_; }

 private:
  std::string setting_;
};

// The largest magnitude (SI) any setting of a quantity may have: a few turns of angle, a
// building's length, a forklift's force. What grows with a setting (roots collected over an
// interval, a linear solve's numbers) stays bounded; the study loader checks every setting.
double SettingLimit(Quantity q);

// Checks for factories; both throw SettingError naming the setting.
// [lower, upper] with lower <= upper.
void RequireIntervalSetting(const Settings& s, const std::string& name);
// A whole number >= min_value (counts, seeds), returned as int.
int WholeSetting(const Settings& s, const std::string& name, int min_value);

struct EvaluatorSpec {
  std::string name;
  std::string description;
  std::string problem_kind;  // the ProblemSpec kind it evaluates
  std::vector<SettingSpec> settings;
  // `settings` holds every declared setting (defaults filled in by the caller).
  std::function<std::unique_ptr<Evaluator>(const Settings&)> make;

  Settings Defaults() const;
};

const std::vector<EvaluatorSpec>& EvaluatorRegistry();
const EvaluatorSpec* FindEvaluator(std::string_view name);

}  // namespace rehabopt
