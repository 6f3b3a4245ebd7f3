#pragma once
// The evaluators a study can name, the settings each accepts and how to build one.
#include <functional>
#include <limits>
#include <cstdint>
#include <map>
#include <optional>
#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "evaluators/evaluator.hpp"
#include "problems/registry.hpp"

namespace rehabopt {

// Setting values in SI; every setting is a vector of numbers.
using Settings = std::map<std::string, std::vector<double>, std::less<>>;

// What a setting holds. Every setting declares its type, unit, default and range once; the
// study loader checks a study's values against it (with file:line), `rehabopt list` prints
// it, and EvaluatorSpec::Make / AnalysisSpec::Make check again for callers that are not the
// loader, with the same function.
enum class SettingType {
  kNumber,    // one number
  kWhole,     // one whole number: a count or a seed
  kInterval,  // [lower, upper] with lower <= upper
  kNumbers,   // exactly as many numbers as the default (a load box, a posture)
  kList,      // 1 to kMaxListSetting numbers
  kTable,     // a CSV file the study names (`<name> = "file.csv"`), read by the loader into rows
              // of the setting's columns: row-major numbers, empty by default (no file)
  kChoice,    // one word of `choices` (`<name> = "word"`), held as its index
};
inline constexpr std::size_t kMaxListSetting = 1000;

// One column of a kTable setting.
struct TableColumn {
  std::string name;              // without unit suffix: the header writes it with one (`elevation_deg`)
  Quantity quantity;
  double lower, upper;           // SI; each cell within them
  std::optional<double> absent;  // SI value of every row when the file lacks the column; nullopt: required
  bool whole = false;            // whole numbers only
};
inline constexpr std::size_t kMaxTableSettingRows = 1000000;
inline constexpr std::uintmax_t kMaxTableFileBytes = 64u << 20;

struct SettingSpec {
  std::string name;  // without unit suffix
  Quantity quantity;
  std::vector<double> default_value;  // SI
  std::string description;
  SettingType type = SettingType::kNumber;
  // Every value's range (SI), within +-SettingLimit(quantity) in any case.
  double lower = -std::numeric_limits<double>::infinity();
  double upper = std::numeric_limits<double>::infinity();
  std::vector<TableColumn> columns;  // kTable: the file's columns, in the order of the values
  std::vector<std::string> choices;  // kChoice: the words, the value being one's index
  // What the robot must do (a region, a load, a motion, obstacles), as against how finely it is
  // looked at (samples, nodes, steps): a study may state it once, in [requirements], for every
  // evaluator and analysis that declares it. One default per name and problem kind (tested).
  bool requirement = false;
  std::string formerly;  // an earlier name, still read (with a warning naming the new one)
};

// `specs`, each marked a requirement.
std::vector<SettingSpec> Requirements(std::vector<SettingSpec> specs);
// `spec`, read under its earlier name `old_name` too.
SettingSpec Formerly(std::string old_name, SettingSpec spec);

// The largest whole number a count setting may be: 10^8 (samples, nodes, steps); seeds go
// to 2^53 - 1, the largest whole number a double holds exactly.
inline constexpr double kMaxCountSetting = 1e8;
inline constexpr double kMaxSeedSetting = 9007199254740991.0;

inline constexpr double kUnbounded = std::numeric_limits<double>::infinity();
SettingSpec NumberSetting(std::string name, Quantity q, double value, std::string description,
                          double lower = -kUnbounded, double upper = kUnbounded);
SettingSpec CountSetting(std::string name, double value, double lower, std::string description,
                         double upper = kMaxCountSetting);
SettingSpec SeedSetting(std::string description);  // "seed", default 1
SettingSpec IntervalSetting(std::string name, Quantity q, double lower_value, double upper_value, std::string description,
                            double lower = -kUnbounded, double upper = kUnbounded);
SettingSpec NumbersSetting(std::string name, Quantity q, std::vector<double> values, std::string description,
                           double lower = -kUnbounded, double upper = kUnbounded);
SettingSpec TableSetting(std::string name, std::vector<TableColumn> columns, std::string description);
SettingSpec ChoiceSetting(std::string name, std::vector<std::string> choices, std::size_t default_index,
                          std::string description);
SettingSpec ListSetting(std::string name, Quantity q, std::vector<double> values, std::string description,
                        double lower = -kUnbounded, double upper = kUnbounded);

// Thrown for a setting value that cannot be accepted; names the setting so that the study
// loader can point at its line.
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
// interval, a linear solve's numbers) stays bounded.
double SettingLimit(Quantity q);

// The settings every Monte-Carlo evaluator has, declared once: `samples` (its count) and
// `seed` (of its common random numbers, the same for every design). An EvaluatorSpec with
// them says so (monte_carlo), and the record keeps their values with each evaluation.
std::vector<SettingSpec> MonteCarloSettings(double samples, std::string samples_description);
std::vector<SettingSpec> JoinSettings(std::vector<SettingSpec> a, const std::vector<SettingSpec>& b);

// "" when `values` (SI) are what `spec` takes, else why not, in the setting's display unit:
// "samples must be a whole number from 1 to 100000000, got 0.5".
std::string SettingProblem(const SettingSpec& spec, const std::vector<double>& values);
// The same, in the unit the study wrote (`_rad` for a setting shown in degrees).
std::string SettingProblem(const SettingSpec& spec, const std::vector<double>& values, const Unit& written);
// Every declared setting at its default.
Settings DefaultSettings(const std::vector<SettingSpec>& specs);
// Every setting of `settings` against its spec; throws SettingError for the first wrong one.
void CheckSettings(const std::vector<SettingSpec>& specs, const Settings& settings);
// The type, unit, default and range, as `rehabopt list` prints them.
std::string SettingSummary(const SettingSpec& spec);
// A choice setting's words, quoted: "rigid", "handle".
std::string ChoicesText(const SettingSpec& spec);

// A whole-number setting (already checked) as an integer.
long long WholeValue(const Settings& s, const std::string& name);

struct EvaluatorSpec {
  std::string name;
  std::string description;
  std::vector<std::string> problem_kinds;  // the problem kinds it evaluates
  std::vector<SettingSpec> settings;
  // Builds the evaluator of a problem (one of problem_kinds) from checked settings (every
  // declared one, defaults filled in).
  std::function<std::unique_ptr<Evaluator>(const Settings&, const ProblemSpec&)> factory;
  bool monte_carlo = false;  // its settings include MonteCarloSettings

  bool Evaluates(std::string_view kind) const;
  Settings Defaults() const;
  // CheckSettings, then the factory (which checks what depends on several settings); throws
  // std::invalid_argument for a problem of another kind.
  std::unique_ptr<Evaluator> Make(const Settings& settings, const ProblemSpec& problem) const;
  // For the first of problem_kinds at its smallest shape (SmallestProblem).
  std::unique_ptr<Evaluator> Make(const Settings& settings) const;
};

// "a, b or c": the kinds of an evaluator or analysis, as `list` and errors show them.
std::string KindsText(const std::vector<std::string>& kinds);

const std::vector<EvaluatorSpec>& EvaluatorRegistry();
const EvaluatorSpec* FindEvaluator(std::string_view name);

}  // namespace rehabopt
