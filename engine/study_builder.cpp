#include "engine/study_builder.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <optional>

#include "engine/derived_parameters.hpp"

namespace rehabopt::study_loading {

Study Build(Reader& reader, const StudySpec& spec, const std::string& file_name) {
  Study s;
  s.file = file_name;
  s.resolved = spec;
  s.resolved.sweep.reset();  // a study of a [sweep] is one of its values
  StudyBuilder(reader, spec, s).Build();
  s.warnings = reader.warnings();
  return s;
}

void StudyBuilder::Build() {
  // [run] is what rehabopt writes into study.resolved.toml about a run (version, host,
  // threads); it does not change the study, so a resolved file loads as it is.
  ReadStudyTable();
  ReadSweptValues();
  if (!ReadProblem()) return;  // the rest depends on the problem kind
  ReadAnalyses();
  if (spec_.design.empty() && !s_.analyses.empty()) {
    // An analysis study: the robot of [problem], analysed; nothing to optimise.
    const std::pair<const char*, std::optional<Where>> others[] = {
        {"objective", spec_.objective.empty() ? std::nullopt : std::optional(spec_.objective.at)},
        {"residual", spec_.residual.empty() ? std::nullopt : std::optional(spec_.residual.at)},
        {"constraint", spec_.constraint.empty() ? std::nullopt : std::optional(spec_.constraint.at)},
        {"solver", spec_.solver.empty() ? std::nullopt : std::optional(spec_.solver.at)},
        {"reference", spec_.reference ? std::optional(spec_.reference->at) : std::nullopt},
        {"comparison", spec_.comparison ? std::optional(spec_.comparison->at) : std::nullopt},
        {"pareto", spec_.pareto ? std::optional(spec_.pareto->at) : std::nullopt},
        {"verification", spec_.verification ? std::optional(spec_.verification->at) : std::nullopt}};
    for (const auto& [key, at] : others) {
      if (at) {
        r_.Error(*at, std::string("'") + key + "' needs design variables: a study without [[design]] only runs its "
                                               "[[analysis]] tables");
      }
    }
    ReadFixedParameters();
    CheckRobot();
    CheckSettingsAtStart();
    return;
  }
  ReadDesign();
  ReadFixedParameters();
  CheckRobot();
  ReadObjective();
  ReadConstraints();
  CheckSettingsAtStart();
  ReadSolvers();
  ReadReference();
  ReadComparison();
  CollectMetrics();
  ReadVerification();
}

void StudyBuilder::ReadAnalyses() {
  for (std::size_t k = 0; k < spec_.analysis.items.size(); ++k) {
    const AnalysisSection& t = spec_.analysis.items[k];
    const std::string what = "[[analysis]] #" + std::to_string(k + 1);
    if (!t.kind) continue;
    const std::string& kind = t.kind->value;
    const AnalysisSpec* spec = FindAnalysis(kind);
    if (!spec || !spec->Analyses(s_.problem->kind)) {
      std::vector<std::string> valid;
      for (const auto& a : AnalysisRegistry()) {
        if (a.Analyses(s_.problem->kind)) valid.push_back(a.name);
      }
      r_.Error(t.kind->at, "unknown analysis '" + kind + "' for problem " + s_.problem->kind +
                                            "; valid choices: " + (valid.empty() ? std::string("none") : Join(valid)));
      continue;
    }
    std::map<std::string, Where> where;
    auto settings = ReadSettings(t.settings, what, {"kind"}, spec->settings, "analysis " + spec->name,
                                 &Resolved().analysis.items[k].settings, where);
    if (!settings) continue;
    try {
      s_.analyses.push_back({spec, *settings, spec->Make(*settings, *s_.problem)});
      analysis_sources_[s_.analyses.size() - 1] = {what, t.at, where};
    } catch (const SettingError& e) {
      auto w = where.find(e.setting());
      r_.Error(w != where.end() ? w->second : t.at, what + ": " + e.what());
    }
  }
}

Where StudyBuilder::KeySource(const std::string& key) const {
  const SpecEntry* e = FindEntry(spec_.problem->values, key);
  return e ? e->value.at : spec_.problem->at;  // a default: [problem] itself
}

void StudyBuilder::CheckRobot() {
  if (design_failed_) return;
  std::vector<double> p = s_.parameters;
  for (const auto& d : s_.design) p[d.parameter] = d.initial;
  if (s_.derived) {
    std::vector<bool> derived(p.size(), false);
    for (const DerivedParameter& d : s_.derived->derived()) derived[d.parameter] = true;
    for (std::size_t i = 0; i < p.size(); ++i) {
      if (!derived[i] && std::isnan(p[i])) return;  // a missing parameter is reported already
    }
    int failed = -1;
    if (const std::string why = s_.derived->Evaluate(p, &failed); !why.empty()) {
      const DerivedParameter& d = s_.derived->derived()[failed];
      r_.Error(KeySource(d.key), "[problem] " + why + (s_.design.empty() ? "" : " (at the design's initial point)"));
      return;
    }
  }
  for (double v : p) {
    if (std::isnan(v)) return;  // a missing parameter is reported already
  }
  if (s_.problem->check) {
    if (const std::string why = s_.problem->check(p); !why.empty()) {
      r_.Error(spec_.problem->at, s_.problem->kind + (s_.design.empty() ? "" : " at the design's initial point") +
                                             ": " + why);
      return;
    }
  }
  start_ = std::move(p);
}

void StudyBuilder::CheckSettingsAtStart() {
  if (!start_) return;
  auto check = [&](const SettingsSource& src, auto&& check_design) {
    try {
      check_design(*start_);
    } catch (const SettingError& e) {
      const auto w = src.where.find(e.setting());
      r_.Error(w != src.where.end() ? w->second : src.at,
               src.what + ": " + e.what() + (s_.design.empty() ? "" : " (at the design's initial point)"));
    }
  };
  for (const auto& [index, src] : evaluator_sources_) {
    const std::size_t i = index;  // a structured binding is not for a lambda to capture (Clang 14)
    check(src, [&](std::span<const double> p) { s_.evaluators[i].evaluator->CheckDesign(p); });
  }
  for (const auto& [index, src] : analysis_sources_) {
    const std::size_t i = index;
    check(src, [&](std::span<const double> p) { s_.analyses[i].analysis->CheckDesign(p); });
  }
}

void StudyBuilder::ReadStudyTable() {
  if (!spec_.study) return;
  const StudySection& t = *spec_.study;
  if (t.name) {
    const std::string& name = t.name->value;
    const bool ok = IsFolderName(name);
    if (ok && name == kBatchFolder) {
      r_.Error(t.name->at, std::string("[study] name '") + kBatchFolder + "' is taken: <output-dir>/" + kBatchFolder +
                               "/ holds the batch folders; choose another name");
    }
    if (!ok) {
      r_.Error(t.name->at, "[study] name must be 1 to " + std::to_string(StudyLimits::kNameLength) +
                               " letters, digits, '_', '-' or '.', not starting with '.' (it names the results "
                               "folder), got '" + name.substr(0, 80) +
                               (name.size() > 80 ? "...' (" + std::to_string(name.size()) + " characters)" : "'"));
    }
    s_.name = name;
  }
  s_.description = t.description ? t.description->value : "";
  if (t.seed) s_.seed = static_cast<std::uint64_t>(t.seed->value);
  Resolved().study->seed = Written<std::int64_t>{static_cast<std::int64_t>(s_.seed), t.seed ? t.seed->at : Where{}};
}

void StudyBuilder::ReadSweptValues() {
  if (!spec_.run) return;
  for (const SpecEntry& e : spec_.run->sweep) {
    const std::string& k = e.key;
    const auto v = NumbersOf(e.value);
    if (!v) {
      r_.Error(e.value.at, "[run] sweep: '" + k + "' must be a number or an array of numbers");
      continue;
    }
    // Each table the key sets has this value.
    std::vector<std::optional<std::vector<double>>> set;
    if (k.rfind("solver.", 0) == 0) {
      const SolverNumberKey* key = FindSolverNumber(k.substr(7));
      for (const SolverSection& t : spec_.solver.items) {
        const auto x = key ? SolverNumber(t, *key) : std::nullopt;
        set.push_back(x ? std::optional(std::vector<double>{*x}) : std::nullopt);
      }
    } else if (const SpecEntry* p = spec_.problem ? FindEntry(spec_.problem->values, k) : nullptr) {
      set.push_back(NumbersOf(p->value));
    } else {
      for (const std::vector<SpecEntry>* t : SettingTables(spec_, k, nullptr)) {
        const SpecEntry* s = FindEntry(*t, k);
        set.push_back(s ? NumbersOf(s->value) : std::nullopt);
      }
    }
    if (set.empty() || !std::all_of(set.begin(), set.end(), [&](const auto& x) { return x == v; })) {
      std::string shown;
      for (double x : *v) {
        if (!shown.empty()) shown += ", ";
        shown += Num(x);
      }
      if (v->size() > 1) shown = "[" + shown + "]";
      r_.Error(e.value.at, "[run] sweep: '" + k + "' = " + shown + " is not what this study sets ([run] is written "
                                                                   "by rehabopt, from a [sweep])");
      continue;
    }
    s_.swept.push_back({k, *v, e.value.type == SpecValue::Type::kInteger});
  }
}

bool StudyBuilder::ReadProblem() {
  if (!spec_.problem || !spec_.problem->kind) return false;
  const ProblemSection& t = *spec_.problem;
  const ProblemKind* problem_kind = FindProblem(t.kind->value);
  if (!problem_kind) {
    std::vector<std::string> kinds;
    for (const auto& p : ProblemRegistry()) kinds.push_back(p.kind);
    r_.Error(t.kind->at, "unknown problem kind '" + t.kind->value + "'; valid choices: " + Join(kinds));
    return false;
  }
  Shape shape;
  bool shaped = true;
  for (const ShapeKey& key : problem_kind->shape_keys) {
    const SpecEntry* e = FindEntry(t.values, key.name);
    if (!e) {
      r_.Error(t.at, "[problem]: " + problem_kind->kind + " needs '" + key.name + "' (" + key.description +
                         ", a whole number from " + std::to_string(key.lower) + " to " + std::to_string(key.upper) + ")");
      shaped = false;
    } else if (auto v = r_.Integer(e->value, key.name, "[problem]", key.lower, key.upper)) {
      shape.emplace(key.name, static_cast<int>(*v));
    } else {
      shaped = false;
    }
  }
  if (!shaped) return false;
  s_.problem = problem_kind->MakeProblem(shape);
  s_.parameters.assign(s_.problem->parameters.size(), std::nan(""));
  return true;
}

namespace {

// A parameter name with a number between underscores, "anchor_6_x": its text before the
// number, the number, and its text after (nullopt for a name without one).
struct NumberedName {
  std::string head, tail;
  long number;
};
std::optional<NumberedName> Numbered(const std::string& name) {
  for (std::size_t i = 0; i < name.size(); ++i) {
    if (name[i] != '_' || i + 1 >= name.size() || !std::isdigit(static_cast<unsigned char>(name[i + 1]))) continue;
    std::size_t end = i + 1;
    while (end < name.size() && std::isdigit(static_cast<unsigned char>(name[end]))) ++end;
    if (end - i > 9 || (end < name.size() && name[end] != '_')) continue;
    return NumberedName{name.substr(0, i + 1), name.substr(end), std::stol(name.substr(i + 1, end - i - 1))};
  }
  return std::nullopt;
}

// Why a numbered name is not a parameter of a shaped problem, e.g. "with cables = 5,
// anchor_<i>_x runs from i = 1 to 5" for anchor_6_x; "" when no parameter is numbered so.
std::string NumberedHint(const ProblemSpec& problem, const std::string& base) {
  const auto wanted = Numbered(base);
  if (!wanted || problem.shape.empty()) return "";
  long lo = 0, hi = -1;
  for (const ParameterSpec& p : problem.parameters) {
    const auto n = Numbered(p.name);
    if (!n || n->head != wanted->head || n->tail != wanted->tail) continue;
    lo = hi < lo ? n->number : std::min(lo, n->number);
    hi = std::max(hi, n->number);
  }
  if (hi < lo) return "";
  std::string shape;
  for (const auto& [key, value] : problem.shape) shape += (shape.empty() ? "" : ", ") + key + " = " + std::to_string(value);
  return "with " + shape + ", " + wanted->head + "<i>" + wanted->tail + " runs from i = " + std::to_string(lo) +
         " to " + std::to_string(hi);
}

}  // namespace

int StudyBuilder::Parameter(const std::string& written, const Where& at, Unit* unit) {
  const UnitName un = SplitUnitName(written);
  const int idx = s_.problem->IndexOf(un.base);
  if (idx < 0) {
    const std::string head = "'" + written + "' is not a parameter of " + s_.problem->kind;
    if (const std::string hint = NumberedHint(*s_.problem, un.base); !hint.empty()) {
      r_.Error(at, head + ": " + hint + " (`rehabopt list` shows every parameter)");
      return -1;
    }
    std::vector<std::string> valid;
    for (const auto& p : s_.problem->parameters) valid.push_back(AcceptedSpellings(p.name, p.quantity));
    r_.Error(at, head + "; valid: " + Join(valid));
    return -1;
  }
  const ParameterSpec& p = s_.problem->parameters[idx];
  if (un.unit.quantity != p.quantity) {
    r_.Error(at, "'" + written + "': parameter '" + p.name + "' is " + std::string(QuantityName(p.quantity)) +
                     "; write it as " + AcceptedSpellings(p.name, p.quantity));
    return -1;
  }
  *unit = un.unit;
  return idx;
}

bool StudyBuilder::InPhysicalRange(int idx, double si, const Where& at, const std::string& written,
                                   const Unit& unit) {
  const ParameterSpec& p = s_.problem->parameters[idx];
  if (si < p.lower - 1e-12 || si > p.upper + 1e-12) {
    r_.Error(at, "'" + written + "' = " + Num(si / unit.to_si) + " is outside the range of " + p.name +
                     ", [" + Num(p.lower / unit.to_si) + ", " + Num(p.upper / unit.to_si) + "]");
    return false;
  }
  return true;
}

void StudyBuilder::ReadDesign() {
  if (spec_.design.empty()) {
    r_.Error(spec_.at, "missing [[design]]: a study needs at least one design variable (or, to analyse a fixed "
                       "robot, [[analysis]] tables instead)");
  }
  for (std::size_t k = 0; k < spec_.design.items.size(); ++k) {
    const DesignSection& t = spec_.design.items[k];
    auto v = ReadDesignEntry(t, "[[design]] #" + std::to_string(k + 1));
    if (!v) {
      design_failed_ = true;
      continue;
    }
    if (!t.initial) {
      // The midpoint, from the bounds as written (no SI round trip); a written initial stays.
      Resolved().design.items[k].initial = Written<double>{0.5 * (t.lower->value + t.upper->value), {}};
    }
    s_.design.push_back(*v);
  }
}

std::optional<DesignVariable> StudyBuilder::ReadDesignEntry(const DesignSection& t, const std::string& what) {
  if (!t.name) return std::nullopt;
  const std::string& name = t.name->value;
  DesignVariable v;
  v.name = name;
  v.parameter = Parameter(name, t.name->at, &v.unit);
  if (v.parameter < 0 || !t.lower || !t.upper) return std::nullopt;
  for (const auto& d : s_.design) {
    if (d.parameter == v.parameter) {
      r_.Error(t.name->at, "parameter of '" + name + "' is already a design variable ('" + d.name + "')");
      return std::nullopt;
    }
  }
  const double lo = t.lower->value, hi = t.upper->value;
  if (lo > hi) {
    r_.Error(t.lower->at, what + " '" + name + "': lower = " + Num(lo) + " > upper = " + Num(hi));
    return std::nullopt;
  }
  if (t.initial && (t.initial->value < lo || t.initial->value > hi)) {
    r_.Error(t.initial->at, what + " '" + name + "': initial = " + Num(t.initial->value) + " is outside [" + Num(lo) +
                                ", " + Num(hi) + "]");
    return std::nullopt;
  }
  if (t.grid_step && !(t.grid_step->value > 0)) {
    r_.Error(t.grid_step->at, what + " '" + name + "': grid_step must be > 0, got " + Num(t.grid_step->value));
    return std::nullopt;
  }
  const double u = v.unit.to_si;
  if (!InPhysicalRange(v.parameter, lo * u, t.lower->at, name, v.unit) ||
      !InPhysicalRange(v.parameter, hi * u, t.upper->at, name, v.unit)) {
    return std::nullopt;
  }
  v.lower = lo * u, v.upper = hi * u;
  v.initial = (t.initial ? t.initial->value : 0.5 * (lo + hi)) * u;
  if (t.grid_step) v.grid_step = t.grid_step->value * u;
  return v;
}

void StudyBuilder::ReadFixedParameters() {
  std::vector<bool> fixed(s_.parameters.size(), false);
  std::vector<std::string> written_as(s_.parameters.size());
  std::vector<DerivedParameter> derived;
  // In the order of the file, so that "given twice" is said of the second.
  for (const SpecEntry& e : spec_.problem->values) {
    if (s_.problem->shape.contains(e.key)) continue;
    const std::string& written = e.key;
    const SpecValue& node = e.value;
    Unit unit;
    const int idx = Parameter(written, e.key_at, &unit);
    if (idx < 0) continue;
    if (!written_as[idx].empty()) {
      r_.Error(e.key_at, "'" + written + "': parameter '" + s_.problem->parameters[idx].name +
                                 "' is already given as '" + written_as[idx] + "'");
      continue;
    }
    written_as[idx] = written;
    fixed[idx] = true;  // given: what is wrong with its value is said at it, not as "no value"
    for (const auto& d : s_.design) {
      if (d.parameter == idx) {
        r_.Error(e.key_at, "'" + written + "' is fixed in [problem] and also a design variable ('" + d.name + "')");
      }
    }
    if (node.type == SpecValue::Type::kString) {
      const ParameterSpec& p = s_.problem->parameters[idx];
      derived.push_back({written, idx, unit, p.lower, p.upper, node.text, {}});
      continue;
    }
    if (!node.is_number()) {
      r_.Error(node.at, "key '" + written + "' in [problem] must be a number, or an expression of other "
                                                  "parameters in quotes (\"1.5 * a_mm\")");
      continue;
    }
    auto v = r_.Number(node, written, "[problem]");
    if (!v) continue;
    if (!InPhysicalRange(idx, *v * unit.to_si, node.at, written, unit)) continue;
    s_.parameters[idx] = *v * unit.to_si;
  }
  for (const auto& d : s_.design) fixed[d.parameter] = true;
  // A parameter left out that has a default takes its source's value, as an expression, or
  // its default value, written into the resolved study in its display unit.
  for (std::size_t i = 0; i < fixed.size(); ++i) {
    const ParameterSpec& p = s_.problem->parameters[i];
    if (fixed[i]) continue;
    if (p.default_value) {
      const Unit unit = DisplayUnit(p.quantity);
      s_.parameters[i] = *p.default_value;
      SetEntry(Resolved().problem->values, WithUnit(p.name, unit),
               SpecValue::Float(std::stod(Num15(*p.default_value / unit.to_si))));
      fixed[i] = true;
      continue;
    }
    if (p.default_from.empty()) continue;
    const ParameterSpec& from = s_.problem->parameters[s_.problem->IndexOf(p.default_from)];
    const Unit unit = DisplayUnit(p.quantity);
    DerivedParameter d{WithUnit(p.name, unit), static_cast<int>(i), unit, p.lower, p.upper,
                       WithUnit(from.name, DisplayUnit(from.quantity)), {}};
    d.by_default = true;
    derived.push_back(std::move(d));
    fixed[i] = true;
  }
  // A broken [[design]] entry already has its error; "no value" would only repeat it.
  for (std::size_t i = 0; i < fixed.size() && !design_failed_; ++i) {
    const ParameterSpec& p = s_.problem->parameters[i];
    if (!fixed[i]) {
      r_.Error(spec_.problem->at, "parameter '" + p.name + "' has no value: add " +
                                             AcceptedSpellings(p.name, p.quantity) +
                                             " to [problem], or a [[design]] entry for it");
    }
  }
  if (!derived.empty()) ReadDerived(std::move(derived));
}

namespace {
// Where `name` stands as a whole name in `expression` (-1: nowhere).
int NamePosition(const std::string& expression, const std::string& name) {
  auto is_name_char = [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; };
  for (std::size_t at = expression.find(name); at != std::string::npos; at = expression.find(name, at + 1)) {
    const std::size_t end = at + name.size();
    if ((at == 0 || !is_name_char(expression[at - 1])) && (end == expression.size() || !is_name_char(expression[end]))) {
      return static_cast<int>(at);
    }
  }
  return -1;
}
}  // namespace

void StudyBuilder::ReadDerived(std::vector<DerivedParameter> derived) {
  bool ok = true;
  std::vector<DerivedParameter> parsed_fine;
  for (DerivedParameter& d : derived) {
    const SpecEntry* written = FindEntry(spec_.problem->values, d.key);
    // The file position of the expression's character `at` (after the opening quote).
    auto at = [&](int position) {
      Where r = written ? written->value.at : spec_.problem->at;
      // Counted on one line, after the opening quote ('...' or "..."; not a multi-line string).
      if (position >= 0 && written && d.expression.find('\n') == std::string::npos) {
        // muParser may point one past the end: at most the closing quote.
        const auto within = std::min<std::size_t>(static_cast<std::size_t>(position), d.expression.size());
        r.column += static_cast<std::uint32_t>(within + 1);
      }
      return r;
    };
    const std::string head = "[problem] " + d.key + " = \"" + d.expression.substr(0, 200) + "\": ";
    ParsedExpression parsed = ParseExpression(d.expression);
    if (!parsed.error.empty()) {
      // muParser ends its messages with "at position N"; the file position says it.
      const auto tail = parsed.error.rfind(" at position ");
      r_.Error(at(parsed.position), head + (tail == std::string::npos ? parsed.error : parsed.error.substr(0, tail)));
      ok = false;
      continue;
    }
    for (const std::string& name : parsed.names) {
      const UnitName un = SplitUnitName(name);
      const int idx = s_.problem->IndexOf(un.base);
      const int column = NamePosition(d.expression, name);
      if (idx < 0 || s_.problem->parameters[idx].quantity != un.unit.quantity) {
        std::vector<std::string> valid;
        for (const auto& p : s_.problem->parameters) valid.push_back(AcceptedSpellings(p.name, p.quantity));
        std::string why;
        if (std::isdigit(static_cast<unsigned char>(name[0]))) {  // a literal muParser cannot read
          why.append("'").append(name.substr(0, 40)).append("' is not a number it can read");
        } else if (idx < 0) {
          why.append("unknown name '").append(name).append("'");
        } else {
          why.append("'").append(name).append("': parameter '").append(un.base).append("' is ");
          why.append(QuantityName(s_.problem->parameters[idx].quantity));
        }
        r_.Error(at(column), head + why + "; an expression names parameters in a unit of theirs: " + Join(valid));
        ok = false;
        continue;
      }
      d.inputs.push_back({name, idx, un.unit.to_si});
    }
    if (d.inputs.size() == parsed.names.size()) parsed_fine.push_back(d);
  }
  // Every cycle among the others is said, also when another expression has an error.
  for (std::string cycle; !(cycle = SortByDependency(parsed_fine)).empty();) {
    const std::string first = cycle.substr(0, cycle.find(' '));
    r_.Error(KeySource(first), "[problem] derived parameters refer to themselves: " + cycle + "; give one of them a number");
    ok = false;
    std::erase_if(parsed_fine, [&](const DerivedParameter& d) {
      return (" " + cycle + " ").find(" " + d.key + " ") != std::string::npos;
    });
  }
  if (ok) s_.derived = std::make_shared<const ParameterExpressions>(std::move(parsed_fine));
}

}  // namespace rehabopt::study_loading
