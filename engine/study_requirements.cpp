#include "engine/study_requirements.hpp"

#include <algorithm>
#include <set>

#include "engine/study_builder.hpp"

namespace rehabopt::study_loading {
namespace {

// Every requirement the tables of `spec` declare, as a study writes it (in its display unit).
std::string RequirementKeys(const StudySpec& spec) {
  std::set<std::string> keys;
  auto add = [&](const std::vector<SettingSpec>& declared) {
    for (const SettingSpec& ss : declared) {
      if (ss.requirement) keys.insert(WithUnit(ss.name, DisplayUnit(ss.quantity)));
    }
  };
  auto evaluators = [&](const auto& list) {
    for (const auto& t : list.items) {
      if (!t.evaluator) continue;
      if (const EvaluatorSpec* e = FindEvaluator(t.evaluator->value)) add(e->settings);
    }
  };
  evaluators(spec.objective);
  evaluators(spec.constraint);
  evaluators(spec.residual);
  for (const auto& a : spec.analysis.items) {
    if (!a.kind) continue;
    if (const AnalysisSpec* as = FindAnalysis(a.kind->value)) add(as->settings);
  }
  if (keys.empty()) return "none (no evaluator or analysis of this study has one)";
  return Join(std::vector<std::string>(keys.begin(), keys.end()));
}

}  // namespace

void PutRequirements(Reader& r, StudySpec& spec) {
  if (!spec.requirements) return;
  for (const SpecEntry& e : spec.requirements->values) {
    std::vector<const SettingSpec*> declared;
    const std::vector<std::vector<SpecEntry>*> tables = SettingTables(spec, e.key, nullptr, &declared);
    if (tables.empty()) {
      r.Error(e.key_at, "[requirements]: '" + e.key + "' is not a setting of an evaluator or analysis this study uses; "
                                                     "its requirements: " + RequirementKeys(spec));
      continue;
    }
    if (!declared.front()->requirement) {
      r.Error(e.key_at, "[requirements]: '" + e.key + "' says how finely an evaluator or analysis looks, not what the "
                                                     "robot must do: set it in each table that needs it");
      continue;
    }
    const std::string base = SplitUnitName(e.key).base;
    for (std::size_t k = 0; k < tables.size(); ++k) {
      // A table's own value wins, in any unit and under the setting's earlier name too.
      const bool own = std::any_of(tables[k]->begin(), tables[k]->end(), [&](const SpecEntry& mine) {
        const std::string b = SplitUnitName(mine.key).base;
        return b == base || (!declared[k]->formerly.empty() && b == declared[k]->formerly);
      });
      // Written after the table's own keys, among those rehabopt adds; its value keeps the
      // line of [requirements], where a bad one is reported.
      if (!own) SetEntry(*tables[k], e.key, e.value);
    }
  }
}

}  // namespace rehabopt::study_loading
