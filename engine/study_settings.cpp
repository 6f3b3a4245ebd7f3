#include "engine/study_builder.hpp"

#include <algorithm>
#include <filesystem>

#include "engine/csv_table.hpp"

// The settings of evaluators and analyses: each value read against its declaration, table
// settings from their CSV files, and the evaluator built.
namespace rehabopt::study_loading {

std::optional<std::vector<double>> StudyBuilder::ReadTableSetting(const SettingSpec& spec, const SpecEntry& entry,
                                                                  const std::string& what,
                                                                  std::vector<SpecEntry>* resolved) {
  const std::string& key = entry.key;
  const Where& at = entry.value.at;
  if (entry.value.type != SpecValue::Type::kString) {
    r_.Error(at, "key '" + key + "' in " + what + " must be a string");
    return std::nullopt;
  }
  const std::string& file = entry.value.text;
  const std::optional<InputText> input = ReadInputFile(file, key, at, kMaxTableFileBytes);
  if (!input) return std::nullopt;
  try {
    std::vector<double> values = ParseCsvTable(input->text, spec.columns, kMaxTableSettingRows, input->path.string());
    // Absolute in the resolved study, which is read from the results folder on resume.
    if (resolved) SetEntry(*resolved, key, SpecValue::String(input->path.string()));
    return values;
  } catch (const std::invalid_argument& e) {
    r_.Error(at, key + ": " + e.what());
    return std::nullopt;
  }
}

std::optional<Settings> StudyBuilder::ReadSettings(const std::vector<SpecEntry>& given, const std::string& what,
                                                   const std::vector<std::string>& own_keys,
                                                   const std::vector<SettingSpec>& specs, const std::string& owner,
                                                   std::vector<SpecEntry>* resolved, std::map<std::string, Where>& where) {
  Settings settings = DefaultSettings(specs);
  std::vector<std::string> allowed = own_keys;
  for (const SettingSpec& ss : specs) allowed.push_back(AcceptedSpellings(ss.name, ss.quantity));
  bool ok = true;
  // Checked in the order of the file: its first unknown key is said first.
  for (const SpecEntry& entry : given) {
    const std::string& k = entry.key;
    const SpecValue& node = entry.value;
    const UnitName un = SplitUnitName(k);
    auto it = std::find_if(specs.begin(), specs.end(), [&](const SettingSpec& ss) { return ss.name == un.base; });
    if (it == specs.end()) {  // a setting's earlier name: read as the new one, which the resolved study writes
      it = std::find_if(specs.begin(), specs.end(), [&](const SettingSpec& ss) { return ss.formerly == un.base; });
      if (it != specs.end() && it->quantity == un.unit.quantity) {
        const std::string now = WithUnit(it->name, un.unit);
        r_.Warning(entry.key_at, "'" + k + "' in " + what + " (" + owner + ") is now '" + now + "'; read as that");
        if (resolved) {
          for (SpecEntry& e : *resolved) {
            if (e.key == k) e.key = now;
          }
        }
      }
    }
    if (it == specs.end() || it->quantity != un.unit.quantity) {
      r_.Error(entry.key_at, "unknown key '" + k + "' in " + what + " (" + owner + "); valid keys: " + Join(allowed));
      ok = false;
      continue;
    }
    if (it->type == SettingType::kTable) {
      auto values = ReadTableSetting(*it, entry, what, resolved);
      if (!values) {
        ok = false;
        continue;
      }
      settings[it->name] = std::move(*values);
      where[it->name] = node.at;
      continue;
    }
    if (it->type == SettingType::kChoice) {
      const auto word = std::find(it->choices.begin(), it->choices.end(), node.text);
      if (node.type != SpecValue::Type::kString || word == it->choices.end()) {
        r_.Error(node.at, "key '" + k + "' in " + what + " (" + owner + ") must be one of " + ChoicesText(*it));
        ok = false;
        continue;
      }
      settings[it->name] = {static_cast<double>(word - it->choices.begin())};
      where[it->name] = node.at;
      continue;
    }
    // Any length for a list; SettingProblem says what a list may hold.
    auto values = r_.Numbers(node, k, what, it->type == SettingType::kList ? 0 : it->default_value.size());
    if (!values) {
      ok = false;
      continue;
    }
    for (double& v : *values) v *= un.unit.to_si;
    if (const std::string why = SettingProblem(*it, *values, un.unit); !why.empty()) {
      r_.Error(node.at, "key '" + k + "' in " + what + " (" + owner + "): " + why);
      ok = false;
      continue;
    }
    settings[it->name] = *values;
    where[it->name] = node.at;
  }
  if (!ok) return std::nullopt;
  for (const SettingSpec& ss : specs) {
    if (where.count(ss.name) || !resolved || ss.type == SettingType::kTable) continue;  // no file: no key
    if (ss.type == SettingType::kChoice) {
      SetEntry(*resolved, ss.name, SpecValue::String(ss.choices[static_cast<std::size_t>(ss.default_value[0])]));
      continue;
    }
    const Unit u = DisplayUnit(ss.quantity);
    std::vector<double> shown;
    // A default from SI, in the display unit to 15 digits: -30 deg, not -29.999999999999996.
    for (double v : ss.default_value) shown.push_back(std::stod(Num15(v / u.to_si)));
    SetEntry(*resolved, WithUnit(ss.name, u),
             ss.type == SettingType::kWhole ? SpecValue::Integer(static_cast<std::int64_t>(shown[0]))
                                            : SpecValue::Numbers(shown, shown.size() != 1 || ss.type == SettingType::kList));
  }
  return settings;
}

// The evaluator named in `t`, shared with earlier uses of the same settings.
std::optional<int> StudyBuilder::Use(const EvaluatorSection& t, const std::string& what,
                                     const std::vector<std::string>& own_keys, std::vector<SpecEntry>* resolved) {
  if (!t.evaluator) return std::nullopt;
  const std::string& name = t.evaluator->value;
  const EvaluatorSpec* spec = FindEvaluator(name);
  if (!spec || !spec->Evaluates(s_.problem->kind)) {
    std::vector<std::string> valid;
    for (const auto& e : EvaluatorRegistry()) {
      if (e.Evaluates(s_.problem->kind)) valid.push_back(e.name);
    }
    r_.Error(t.evaluator->at, "unknown evaluator '" + name + "' for problem " +
                                               s_.problem->kind + "; valid choices: " + Join(valid));
    return std::nullopt;
  }
  std::map<std::string, Where> where;
  auto read = ReadSettings(t.settings, what, own_keys, spec->settings, "evaluator " + spec->name, resolved, where);
  if (!read) return std::nullopt;
  const Settings& settings = *read;
  for (std::size_t i = 0; i < s_.evaluators.size(); ++i) {
    if (s_.evaluators[i].spec == spec && s_.evaluators[i].settings == settings) return static_cast<int>(i);
  }
  try {
    s_.evaluators.push_back({spec, settings, spec->Make(settings, *s_.problem)});
    evaluator_sources_[s_.evaluators.size() - 1] = {what, t.at, where};
  } catch (const SettingError& e) {
    auto w = where.find(e.setting());
    r_.Error(w != where.end() ? w->second : t.at, what + ": " + e.what());
    return std::nullopt;
  }
  return static_cast<int>(s_.evaluators.size() - 1);
}

}  // namespace rehabopt::study_loading
