#include "engine/study.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <optional>
#include <set>
#include <sstream>

#include "solvers/sampling.hpp"
#include "evaluators/analysis.hpp"
#include "solvers/registry.hpp"

namespace rehabopt {

std::vector<double> GridAxisFor(const DesignVariable& d, const SolverRun& run) {
  if (!(d.upper > d.lower)) return {d.lower};
  return GridAxis(d.lower, d.upper, d.grid_step.value_or((d.upper - d.lower) / (run.grid_points - 1)));
}

StudyError::StudyError(std::vector<std::string> issues, int unavailable_backends)
    : std::runtime_error([&] {
        std::string all;
        for (const auto& i : issues) all += (all.empty() ? "" : "\n") + i;
        return all;
      }()),
      issues_(std::move(issues)),
      unavailable_backends_(unavailable_backends) {}

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

std::string Join(const std::vector<std::string>& items) {
  std::string s;
  for (const auto& i : items) s += (s.empty() ? "" : ", ") + i;
  return s;
}

// 15 significant digits: what a double converted from SI and back can be trusted to.
std::string Num15(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.15g", v);
  return buf;
}

std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

// Reads one study file and collects every problem it finds.
class Reader {
 public:
  explicit Reader(std::string file) : file_(std::move(file)) {}

  std::vector<std::string>& issues() { return issues_; }
  int unavailable() const { return unavailable_; }

  void Error(const toml::source_region& at, const std::string& message, bool unavailable = false) {
    if (unavailable) ++unavailable_;
    std::ostringstream os;
    os << file_;
    if (at.begin.line > 0) os << ':' << at.begin.line << ':' << at.begin.column;  // 0: a value rehabopt set
    os << ": " << message;
    issues_.push_back(os.str());
  }

  // Every key of `t` must be in `allowed`; `what` names the table in messages.
  void CheckKeys(const toml::table& t, const std::string& what, const std::vector<std::string>& allowed) {
    for (auto&& [key, node] : t) {
      if (std::find(allowed.begin(), allowed.end(), key.str()) == allowed.end()) {
        Error(key.source(), "unknown key '" + std::string(key.str()) + "' in " + what +
                                "; valid keys: " + Join(allowed));
      }
    }
  }

  const toml::table* Table(const toml::table& root, const std::string& key, bool required) {
    const toml::node* n = root.get(key);
    if (!n) {
      if (required) Error(root.source(), "missing table [" + key + "]");
      return nullptr;
    }
    if (!n->is_table()) {
      Error(n->source(), "'" + key + "' must be a table [" + key + "]");
      return nullptr;
    }
    return n->as_table();
  }

  // A table or an array of tables ([[key]]), as a list.
  std::vector<const toml::table*> Tables(const toml::table& root, const std::string& key) {
    std::vector<const toml::table*> out;
    const toml::node* n = root.get(key);
    if (!n) return out;
    if (n->is_table()) {
      out.push_back(n->as_table());
    } else if (n->is_array_of_tables()) {
      for (const toml::node& e : *n->as_array()) out.push_back(e.as_table());
    } else {
      Error(n->source(), "'" + key + "' must be a table [" + key + "] or tables [[" + key + "]]");
    }
    return out;
  }

  std::optional<std::string> String(const toml::table& t, const std::string& key, const std::string& what,
                                    bool required) {
    const toml::node* n = t.get(key);
    if (!n) {
      if (required) Error(t.source(), "missing key '" + key + "' in " + what);
      return std::nullopt;
    }
    if (!n->is_string()) {
      Error(n->source(), "key '" + key + "' in " + what + " must be a string");
      return std::nullopt;
    }
    return std::string(*n->value<std::string_view>());
  }

  std::optional<double> NumberNode(const toml::node& n, const std::string& key, const std::string& what) {
    if (!n.is_number()) {
      Error(n.source(), "key '" + key + "' in " + what + " must be a number");
      return std::nullopt;
    }
    const double v = *n.value<double>();
    if (!std::isfinite(v)) {
      Error(n.source(), "key '" + key + "' in " + what + " must be a finite number, got " + Num(v));
      return std::nullopt;
    }
    return v;
  }

  std::optional<double> Number(const toml::table& t, const std::string& key, const std::string& what,
                               bool required) {
    const toml::node* n = t.get(key);
    if (!n) {
      if (required) Error(t.source(), "missing key '" + key + "' in " + what);
      return std::nullopt;
    }
    return NumberNode(*n, key, what);
  }

  // An integer in [min_value, max_value]: settings are range-checked here, at their line,
  // before anything narrows them.
  std::optional<std::int64_t> Integer(const toml::table& t, const std::string& key, const std::string& what,
                                      std::int64_t min_value, std::int64_t max_value) {
    const toml::node* n = t.get(key);
    if (!n) return std::nullopt;
    if (!n->is_integer()) {
      Error(n->source(), "key '" + key + "' in " + what + " must be an integer");
      return std::nullopt;
    }
    const std::int64_t v = *n->value<std::int64_t>();
    if (v < min_value || v > max_value) {
      Error(n->source(), "key '" + key + "' in " + what + " must be in [" + std::to_string(min_value) + ", " +
                             std::to_string(max_value) + "], got " + std::to_string(v));
      return std::nullopt;
    }
    return v;
  }

  // A number (size 1) or an array of exactly `size` numbers (size 0: one or more).
  std::optional<std::vector<double>> Numbers(const toml::node& n, const std::string& key,
                                             const std::string& what, std::size_t size) {
    std::vector<double> out;
    if (size <= 1 && n.is_number()) {
      auto v = NumberNode(n, key, what);
      if (!v) return std::nullopt;
      return std::vector<double>{*v};
    }
    const toml::array* a = n.as_array();
    if (!a || (size > 0 && a->size() != size) || (size == 0 && a->empty())) {
      Error(n.source(), "key '" + key + "' in " + what + " must be " +
                            (size == 1   ? std::string("a number")
                             : size == 0 ? std::string("a number or an array of numbers")
                                         : "an array of " + std::to_string(size) + " numbers"));
      return std::nullopt;
    }
    for (const toml::node& e : *a) {
      auto v = NumberNode(e, key, what);
      if (!v) return std::nullopt;
      out.push_back(*v);
    }
    return out;
  }

 private:
  std::string file_;
  std::vector<std::string> issues_;
  int unavailable_ = 0;  // issues that only name a back-end this build lacks
};

// The shape of the text, before the TOML parser sees it: a parser that recurses per dotted
// key part or nesting level must not meet a key of 50,000 parts. Strings and comments are
// skipped; a "key run" is a stretch of bare-key characters, blanks, dots and quoted parts.
void CheckTomlShape(std::string_view text, const std::string& file) {
  int line = 1, column = 1, depth = 0, keys = 0, dots = 0;
  auto refuse = [&](const std::string& what) {
    throw StudyError({file + ":" + std::to_string(line) + ":" + std::to_string(column) + ": " + what +
                      "; refused before parsing (limits: docs/study-format.md)"});
  };
  bool line_start = true;
  for (std::size_t i = 0; i < text.size(); ++i, ++column) {
    const char c = text[i];
    if (c == '\n') {
      ++line, column = 0, dots = 0, line_start = true;
      continue;
    }
    if (c == '#') {
      while (i + 1 < text.size() && text[i + 1] != '\n') ++i;
      continue;
    }
    if (c == '"' || c == '\'') {
      const bool multi = text.substr(i, 3) == std::string(3, c);
      const std::size_t open = i;
      i += multi ? 3 : 1;
      for (; i < text.size(); ++i) {
        if (text[i] == '\n') ++line, column = 0;
        if (c == '"' && text[i] == '\\') {
          ++i;
          continue;
        }
        if (text[i] != c) continue;
        if (!multi) break;
        if (text.substr(i, 3) == std::string(3, c)) {
          i += 2;
          while (i + 1 < text.size() && text[i + 1] == c) ++i;  // up to two quotes end the content
          break;
        }
      }
      column += static_cast<int>(i - open);
      line_start = false;
      continue;
    }
    if (c == '[' || c == '{') {
      if (c == '[' && line_start && depth == 0 && ++keys > StudyLimits::kKeys) {
        refuse("more than " + std::to_string(StudyLimits::kKeys) + " keys and tables");
      }
      if (++depth > StudyLimits::kNesting) {
        refuse("arrays or inline tables nested more than " + std::to_string(StudyLimits::kNesting) + " deep");
      }
      dots = 0;
    } else if (c == ']' || c == '}') {
      depth = std::max(0, depth - 1);
      dots = 0;
    } else if (c == '=') {
      if (++keys > StudyLimits::kKeys) refuse("more than " + std::to_string(StudyLimits::kKeys) + " keys and tables");
      dots = 0;
    } else if (c == '.') {
      if (++dots >= StudyLimits::kKeyParts) {
        refuse("a key or table name of more than " + std::to_string(StudyLimits::kKeyParts) + " dotted parts");
      }
    } else if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '+' || c == ' ' ||
                 c == '\t' || c == '\r')) {
      dots = 0;
    }
    if (c != ' ' && c != '\t') line_start = false;
  }
}

toml::array ToArray(const std::vector<double>& v) {
  toml::array a;
  for (double x : v) a.push_back(x);
  return a;
}

// Builds Study from the parsed document; issues go to the reader.
// The tables of a study whose evaluator or analysis declares the one-number setting `key`
// (its name with a unit of its quantity): where a swept setting goes. `spec` gets the
// declaration.
template <typename Root>
auto SettingTables(Root& root, const std::string& key, const SettingSpec** spec) {
  using Table = std::remove_reference_t<decltype(*root.template get_as<toml::table>(""))>;
  std::vector<Table*> tables;
  const UnitName un = SplitUnitName(key);
  auto consider = [&](Table* t, const std::vector<SettingSpec>& settings) {
    for (const SettingSpec& ss : settings) {
      const bool one = ss.type == SettingType::kNumber || ss.type == SettingType::kWhole;
      if (ss.name == un.base && ss.quantity == un.unit.quantity && one) tables.push_back(t), *spec = &ss;
    }
  };
  auto each = [&](const char* name, bool analysis) {
    auto visit = [&](Table* t) {
      const toml::node* which = t ? t->get(analysis ? "kind" : "evaluator") : nullptr;
      if (!which || !which->is_string()) return;
      const std::string n = *which->template value<std::string>();
      if (analysis) {
        if (const AnalysisSpec* a = FindAnalysis(n)) consider(t, a->settings);
      } else if (const EvaluatorSpec* e = FindEvaluator(n)) {
        consider(t, e->settings);
      }
    };
    if (auto* t = root.template get_as<toml::table>(name)) visit(t);
    if (auto* a = root.template get_as<toml::array>(name)) {
      for (auto& node : *a) visit(node.as_table());
    }
  };
  each("objective", false);
  each("constraint", false);
  each("residual", false);
  each("analysis", true);
  return tables;
}

class StudyBuilder {
 public:
  StudyBuilder(Reader& r, const toml::table& root, Study& s) : r_(r), root_(root), s_(s) {}

  void Build() {
    r_.CheckKeys(root_, "the study file",
                 {"study", "problem", "design", "objective", "residual", "constraint", "solver", "reference",
                  "comparison", "pareto", "analysis", "run"});
    // [run] is what rehabopt writes into study.resolved.toml about a run (version, host,
    // threads); it does not change the study, so a resolved file loads as it is.
    ReadStudyTable();
    ReadSweptValues();
    if (!ReadProblem()) return;  // the rest depends on the problem kind
    ReadAnalyses();
    if (!root_.get("design") && !s_.analyses.empty()) {
      // An analysis study: the robot of [problem], analysed; nothing to optimise.
      for (const char* key : {"objective", "residual", "constraint", "solver", "reference", "comparison", "pareto"}) {
        if (const toml::node* n = root_.get(key)) {
          r_.Error(n->source(), std::string("'") + key + "' needs design variables: a study without [[design]] only "
                                                         "runs its [[analysis]] tables");
        }
      }
      ReadFixedParameters();
      CheckRobot();
      return;
    }
    ReadDesign();
    ReadFixedParameters();
    CheckRobot();
    ReadObjective();
    ReadConstraints();
    ReadSolvers();
    ReadReference();
    ReadComparison();
    CollectMetrics();
  }

 private:
  // [[analysis]]: kind and the analysis's settings.
  void ReadAnalyses() {
    const auto tables = r_.Tables(root_, "analysis");
    toml::node* rnode = Resolved().get("analysis");
    for (std::size_t k = 0; k < tables.size(); ++k) {
      const toml::table& t = *tables[k];
      const std::string what = "[[analysis]] #" + std::to_string(k + 1);
      auto kind = r_.String(t, "kind", what, true);
      if (!kind) continue;
      const AnalysisSpec* spec = FindAnalysis(*kind);
      if (!spec || spec->problem_kind != s_.problem->kind) {
        std::vector<std::string> valid;
        for (const auto& a : AnalysisRegistry()) {
          if (a.problem_kind == s_.problem->kind) valid.push_back(a.name);
        }
        r_.Error(t.get("kind")->source(), "unknown analysis '" + *kind + "' for problem " + s_.problem->kind +
                                              "; valid choices: " + (valid.empty() ? std::string("none") : Join(valid)));
        continue;
      }
      toml::table* rt = rnode->is_table() ? rnode->as_table() : (*rnode->as_array())[k].as_table();
      std::map<std::string, toml::source_region> where;
      auto settings = ReadSettings(t, what, {"kind"}, spec->settings, "analysis " + spec->name, rt, where);
      if (!settings) continue;
      try {
        s_.analyses.push_back({spec, *settings, spec->Make(*settings)});
      } catch (const SettingError& e) {
        auto w = where.find(e.setting());
        r_.Error(w != where.end() ? w->second : t.source(), what + ": " + e.what());
      }
    }
  }

  // The problem's own check of the robot, at the fixed values and the design's start.
  void CheckRobot() {
    if (!s_.problem->check || design_failed_) return;
    std::vector<double> p = s_.parameters;
    for (const auto& d : s_.design) p[d.parameter] = d.initial;
    for (double v : p) {
      if (std::isnan(v)) return;  // a missing parameter is reported already
    }
    if (const std::string why = s_.problem->check(p); !why.empty()) {
      r_.Error(problem_table_->source(), s_.problem->kind + (s_.design.empty() ? "" : " at the design's initial point") +
                                             ": " + why);
    }
  }

  void ReadStudyTable() {
    const toml::table* t = r_.Table(root_, "study", true);
    if (!t) return;
    r_.CheckKeys(*t, "[study]", {"name", "description", "seed"});
    if (auto name = r_.String(*t, "name", "[study]", true)) {
      // It names a folder: no '.' or '..', no hidden folder, no separator, a length a file
      // system takes.
      const bool ok = !name->empty() && name->front() != '.' && name->size() <= StudyLimits::kNameLength &&
                      std::all_of(name->begin(), name->end(), [](char c) {
                        return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.';
                      });
      if (!ok) {
        r_.Error(t->get("name")->source(), "[study] name must be 1 to " + std::to_string(StudyLimits::kNameLength) +
                                               " letters, digits, '_', '-' or '.', not starting with '.' (it names the "
                                               "results folder), got '" + name->substr(0, 80) +
                                               (name->size() > 80 ? "...' (" + std::to_string(name->size()) + " characters)" : "'"));
      }
      s_.name = *name;
    }
    s_.description = r_.String(*t, "description", "[study]", false).value_or("");
    if (auto seed = r_.Integer(*t, "seed", "[study]", 0, std::numeric_limits<std::int64_t>::max())) s_.seed = static_cast<std::uint64_t>(*seed);
    Resolved("study").insert_or_assign("seed", static_cast<std::int64_t>(s_.seed));
  }

  // A resolved study of a [sweep] says in [run] sweep which values it was run at; each must
  // be what the study sets (in [problem], or in the tables of a swept setting), so that a
  // hand-written [run] cannot make a summary claim a sweep that did not happen.
  void ReadSweptValues() {
    const toml::table* run = root_.get_as<toml::table>("run");
    const toml::table* sweep = run ? run->get_as<toml::table>("sweep") : nullptr;
    if (!sweep) return;
    for (auto&& [key, node] : *sweep) {
      const std::string k(key.str());
      const auto v = r_.NumberNode(node, k, "[run] sweep");
      if (!v) continue;
      const toml::table* problem = root_.get_as<toml::table>("problem");
      std::vector<const toml::table*> tables;
      if (problem && problem->contains(k)) {
        tables.push_back(problem);
      } else {
        const SettingSpec* setting = nullptr;
        tables = SettingTables(root_, k, &setting);
      }
      const bool set = !tables.empty() && std::all_of(tables.begin(), tables.end(), [&](const toml::table* t) {
        const toml::node* n = t->get(k);
        return n && n->value<double>() == *v;
      });
      if (!set) {
        r_.Error(node.source(), "[run] sweep: '" + k + "' = " + Num(*v) + " is not what this study sets ([run] is "
                                                                          "written by rehabopt, from a [sweep])");
        continue;
      }
      s_.swept.emplace_back(k, *v);
    }
  }

  bool ReadProblem() {
    problem_table_ = r_.Table(root_, "problem", true);
    if (!problem_table_) return false;
    auto kind = r_.String(*problem_table_, "kind", "[problem]", true);
    if (!kind) return false;
    s_.problem = FindProblem(*kind);
    if (!s_.problem) {
      std::vector<std::string> kinds;
      for (const auto& p : ProblemRegistry()) kinds.push_back(p.kind);
      r_.Error(problem_table_->get("kind")->source(),
               "unknown problem kind '" + *kind + "'; valid choices: " + Join(kinds));
      return false;
    }
    s_.parameters.assign(s_.problem->parameters.size(), std::nan(""));
    return true;
  }

  // Resolves a name with unit to a problem parameter; reports what is wrong.
  int Parameter(const std::string& written, const toml::source_region& at, Unit* unit) {
    const UnitName un = SplitUnitName(written);
    const int idx = s_.problem->IndexOf(un.base);
    if (idx < 0) {
      std::vector<std::string> valid;
      for (const auto& p : s_.problem->parameters) valid.push_back(AcceptedSpellings(p.name, p.quantity));
      r_.Error(at, "'" + written + "' is not a parameter of " + s_.problem->kind + "; valid: " + Join(valid));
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

  bool InPhysicalRange(int idx, double si, const toml::source_region& at, const std::string& written,
                       const Unit& unit) {
    const ParameterSpec& p = s_.problem->parameters[idx];
    if (si < p.lower - 1e-12 || si > p.upper + 1e-12) {
      r_.Error(at, "'" + written + "' = " + Num(si / unit.to_si) + " is outside the range of " + p.name +
                       ", [" + Num(p.lower / unit.to_si) + ", " + Num(p.upper / unit.to_si) + "]");
      return false;
    }
    return true;
  }

  void ReadDesign() {
    const std::vector<const toml::table*> tables = r_.Tables(root_, "design");
    if (tables.empty()) {
      r_.Error(root_.source(), "missing [[design]]: a study needs at least one design variable (or, to analyse a fixed "
                               "robot, [[analysis]] tables instead)");
    }
    toml::array* resolved = Resolved().get_as<toml::array>("design");
    for (std::size_t k = 0; k < tables.size(); ++k) {
      auto v = ReadDesignEntry(*tables[k], "[[design]] #" + std::to_string(k + 1));
      if (!v) {
        design_failed_ = true;
        continue;
      }
      if (resolved && k < resolved->size() && !tables[k]->contains("initial")) {
        // The midpoint, from the bounds as written (no SI round trip); a written initial stays.
        const double lower = tables[k]->get("lower")->value<double>().value_or(0.0);
        const double upper = tables[k]->get("upper")->value<double>().value_or(0.0);
        (*resolved)[k].as_table()->insert_or_assign("initial", 0.5 * (lower + upper));
      }
      s_.design.push_back(*v);
    }
  }

  std::optional<DesignVariable> ReadDesignEntry(const toml::table& t, const std::string& what) {
    r_.CheckKeys(t, what, {"name", "lower", "upper", "initial", "grid_step"});
    auto name = r_.String(t, "name", what, true);
    auto lo = r_.Number(t, "lower", what, true);
    auto hi = r_.Number(t, "upper", what, true);
    auto init = r_.Number(t, "initial", what, false);
    auto step = r_.Number(t, "grid_step", what, false);
    if (!name) return std::nullopt;
    DesignVariable v;
    v.name = *name;
    v.parameter = Parameter(*name, t.get("name")->source(), &v.unit);
    if (v.parameter < 0 || !lo || !hi) return std::nullopt;
    for (const auto& d : s_.design) {
      if (d.parameter == v.parameter) {
        r_.Error(t.get("name")->source(), "parameter of '" + *name + "' is already a design variable ('" + d.name + "')");
        return std::nullopt;
      }
    }
    if (*lo > *hi) {
      r_.Error(t.get("lower")->source(), what + " '" + *name + "': lower = " + Num(*lo) + " > upper = " + Num(*hi));
      return std::nullopt;
    }
    if (init && (*init < *lo || *init > *hi)) {
      r_.Error(t.get("initial")->source(), what + " '" + *name + "': initial = " + Num(*init) +
                                               " is outside [" + Num(*lo) + ", " + Num(*hi) + "]");
      return std::nullopt;
    }
    if (step && !(*step > 0)) {
      r_.Error(t.get("grid_step")->source(), what + " '" + *name + "': grid_step must be > 0, got " + Num(*step));
      return std::nullopt;
    }
    const double u = v.unit.to_si;
    if (!InPhysicalRange(v.parameter, *lo * u, t.get("lower")->source(), *name, v.unit) ||
        !InPhysicalRange(v.parameter, *hi * u, t.get("upper")->source(), *name, v.unit)) {
      return std::nullopt;
    }
    v.lower = *lo * u, v.upper = *hi * u;
    v.initial = init.value_or(0.5 * (*lo + *hi)) * u;
    if (step) v.grid_step = *step * u;
    return v;
  }

  void ReadFixedParameters() {
    std::vector<bool> fixed(s_.parameters.size(), false);
    for (auto&& [key, node] : *problem_table_) {
      if (key.str() == "kind") continue;
      Unit unit;
      const int idx = Parameter(std::string(key.str()), key.source(), &unit);
      if (idx < 0) continue;
      auto v = r_.NumberNode(node, std::string(key.str()), "[problem]");
      if (!v) continue;
      const std::string written(key.str());
      for (const auto& d : s_.design) {
        if (d.parameter == idx) {
          r_.Error(key.source(), "'" + written + "' is fixed in [problem] and also a design variable ('" + d.name + "')");
        }
      }
      if (!InPhysicalRange(idx, *v * unit.to_si, node.source(), std::string(key.str()), unit)) continue;
      s_.parameters[idx] = *v * unit.to_si;
      fixed[idx] = true;
    }
    for (const auto& d : s_.design) fixed[d.parameter] = true;
    // A broken [[design]] entry already has its error; "no value" would only repeat it.
    for (std::size_t i = 0; i < fixed.size() && !design_failed_; ++i) {
      const ParameterSpec& p = s_.problem->parameters[i];
      if (!fixed[i]) {
        r_.Error(problem_table_->source(), "parameter '" + p.name + "' has no value: add " +
                                               AcceptedSpellings(p.name, p.quantity) +
                                               " to [problem], or a [[design]] entry for it");
      }
    }
  }

  // The evaluator named in `t` with the settings in `t` (keys not in `own_keys`); shared
  // with earlier uses of the same evaluator and settings.
  // The settings in `t` (every key not in `own_keys`), in SI, defaults filled in and
  // written into `resolved` in their display units; `where` gets each given setting's place.
  std::optional<Settings> ReadSettings(const toml::table& t, const std::string& what,
                                       const std::vector<std::string>& own_keys, const std::vector<SettingSpec>& specs,
                                       const std::string& owner, toml::table* resolved,
                                       std::map<std::string, toml::source_region>& where) {
    Settings settings = DefaultSettings(specs);
    std::vector<std::string> allowed = own_keys;
    for (const SettingSpec& ss : specs) allowed.push_back(AcceptedSpellings(ss.name, ss.quantity));
    bool ok = true;
    for (auto&& [key, node] : t) {
      const std::string k(key.str());
      if (std::find(own_keys.begin(), own_keys.end(), k) != own_keys.end()) continue;
      const UnitName un = SplitUnitName(k);
      const auto it = std::find_if(specs.begin(), specs.end(), [&](const SettingSpec& ss) { return ss.name == un.base; });
      if (it == specs.end() || it->quantity != un.unit.quantity) {
        r_.Error(key.source(), "unknown key '" + k + "' in " + what + " (" + owner + "); valid keys: " + Join(allowed));
        ok = false;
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
        r_.Error(node.source(), "key '" + k + "' in " + what + " (" + owner + "): " + why);
        ok = false;
        continue;
      }
      settings[it->name] = *values;
      where[it->name] = node.source();
    }
    if (!ok) return std::nullopt;
    for (const SettingSpec& ss : specs) {
      if (where.count(ss.name) || !resolved) continue;
      const Unit u = DisplayUnit(ss.quantity);
      std::vector<double> shown;
      // A default from SI, in the display unit to 15 digits: -30 deg, not -29.999999999999996.
      for (double v : ss.default_value) shown.push_back(std::stod(Num15(v / u.to_si)));
      if (ss.type == SettingType::kWhole) {
        resolved->insert_or_assign(WithUnit(ss.name, u), static_cast<std::int64_t>(shown[0]));
      } else if (shown.size() == 1 && ss.type != SettingType::kList) {
        resolved->insert_or_assign(WithUnit(ss.name, u), shown[0]);
      } else {
        resolved->insert_or_assign(WithUnit(ss.name, u), ToArray(shown));
      }
    }
    return settings;
  }

  std::optional<int> Use(const toml::table& t, const std::string& what, const std::vector<std::string>& own_keys,
                         toml::table* resolved) {
    auto name = r_.String(t, "evaluator", what, true);
    if (!name) return std::nullopt;
    const EvaluatorSpec* spec = FindEvaluator(*name);
    if (!spec || spec->problem_kind != s_.problem->kind) {
      std::vector<std::string> valid;
      for (const auto& e : EvaluatorRegistry()) {
        if (e.problem_kind == s_.problem->kind) valid.push_back(e.name);
      }
      r_.Error(t.get("evaluator")->source(), "unknown evaluator '" + *name + "' for problem " +
                                                 s_.problem->kind + "; valid choices: " + Join(valid));
      return std::nullopt;
    }
    std::map<std::string, toml::source_region> where;
    auto read = ReadSettings(t, what, own_keys, spec->settings, "evaluator " + spec->name, resolved, where);
    if (!read) return std::nullopt;
    const Settings& settings = *read;
    for (std::size_t i = 0; i < s_.evaluators.size(); ++i) {
      if (s_.evaluators[i].spec == spec && s_.evaluators[i].settings == settings) return static_cast<int>(i);
    }
    try {
      s_.evaluators.push_back({spec, settings, spec->Make(settings)});
    } catch (const SettingError& e) {
      auto w = where.find(e.setting());
      r_.Error(w != where.end() ? w->second : t.source(), what + ": " + e.what());
      return std::nullopt;
    }
    return static_cast<int>(s_.evaluators.size() - 1);
  }

  std::optional<Metric> Output(int evaluator, const toml::table& t, const std::string& what) {
    auto written = r_.String(t, "output", what, true);
    if (!written) return std::nullopt;
    const Evaluator& e = *s_.evaluators[evaluator].evaluator;
    const UnitName un = SplitUnitName(*written);
    const int idx = e.OutputIndex(un.base);
    std::vector<std::string> valid;
    for (const auto& o : e.outputs()) valid.push_back(AcceptedSpellings(o.name, o.quantity));
    if (idx < 0 || e.outputs()[idx].quantity != un.unit.quantity) {
      r_.Error(t.get("output")->source(), "evaluator " + e.name() + " has no output '" + *written +
                                              "'; valid outputs: " + Join(valid));
      return std::nullopt;
    }
    return Metric{evaluator, idx, Prefix(evaluator) + "." + *written, un.unit};
  }

  // The evaluator's name in labels: "manipulability", or "manipulability#2" for its second
  // use with other settings.
  std::string Prefix(int evaluator) const {
    const std::string& name = s_.evaluators[evaluator].evaluator->name();
    int k = 0;
    for (int i = 0; i <= evaluator; ++i) k += s_.evaluators[i].evaluator->name() == name ? 1 : 0;
    return k == 1 ? name : name + "#" + std::to_string(k);
  }

  void ReadObjective() {
    if (root_.get("residual")) {
      if (const toml::node* o = root_.get("objective")) {
        r_.Error(o->source(), "give either [objective] or [[residual]] tables (least squares), not both");
      }
      ReadResiduals();
      return;
    }
    const auto tables = r_.Tables(root_, "objective");
    if (tables.empty()) {
      if (!root_.get("objective")) r_.Error(root_.source(), "missing table [objective] (or [[residual]] tables)");
      return;
    }
    toml::node* rnode = Resolved().get("objective");
    for (std::size_t k = 0; k < tables.size(); ++k) {
      const std::string what = tables.size() == 1 ? "[objective]" : "[[objective]] #" + std::to_string(k + 1);
      toml::table* rt = rnode->is_table() ? rnode->as_table() : (*rnode->as_array())[k].as_table();
      if (auto o = ReadObjectiveTable(*tables[k], what, rt)) s_.objectives.push_back(*o);
    }
    if (!s_.objectives.empty()) s_.objective = s_.objectives[0].first, s_.maximize = s_.objectives[0].second;
    if (s_.objectives.size() == 1) s_.objectives.clear();  // single objective
    ReadPareto(tables.size());
  }

  std::optional<std::pair<Metric, bool>> ReadObjectiveTable(const toml::table& t, const std::string& what,
                                                            toml::table* resolved) {
    auto ev = Use(t, what, {"evaluator", "output", "sense"}, resolved);
    auto sense = r_.String(t, "sense", what, true);
    // Both spellings, as users write them.
    const bool maximize = sense && (*sense == "maximize" || *sense == "maximise");
    if (sense && !maximize && *sense != "minimize" && *sense != "minimise") {
      r_.Error(t.get("sense")->source(), what + " sense must be \"minimize\" or \"maximize\" (or \"minimise\", "
                                                "\"maximise\"), got \"" + *sense + "\"");
      return std::nullopt;
    }
    if (!ev || !sense) return std::nullopt;
    auto m = Output(*ev, t, what);
    if (!m) return std::nullopt;
    return std::make_pair(*m, maximize);
  }

  void ReadPareto(std::size_t num_objectives) {
    const toml::table* t = r_.Table(root_, "pareto", false);
    if (!t) {
      if (num_objectives >= 2) {
        Resolved().insert_or_assign("pareto", toml::table{{"method", "weighted_sum"}, {"points", s_.pareto.points}});
      }
      return;
    }
    if (num_objectives < 2) {
      r_.Error(t->source(), "[pareto] needs two or more [[objective]] tables");
      return;
    }
    r_.CheckKeys(*t, "[pareto]", {"method", "points"});
    const std::string method = r_.String(*t, "method", "[pareto]", false).value_or("weighted_sum");
    if (method == "epsilon_constraint") {
      s_.pareto.method = ParetoSettings::Method::kEpsilonConstraint;
    } else if (method != "weighted_sum") {
      r_.Error(t->get("method")->source(), "[pareto] method must be \"weighted_sum\" or \"epsilon_constraint\", got \"" +
                                               method + "\"");
    }
    s_.pareto.points =
        static_cast<int>(r_.Integer(*t, "points", "[pareto]", 2, StudyLimits::kParetoPoints).value_or(s_.pareto.points));
    // Sub-problems: weighted sums C(points + k - 2, k - 1), epsilon levels points^(k - 1).
    const auto k = static_cast<long long>(num_objectives);
    long long subproblems = 1;
    for (long long j = 1; j < k && subproblems <= StudyLimits::kParetoSubproblems; ++j) {
      subproblems = s_.pareto.method == ParetoSettings::Method::kWeightedSum
                        ? subproblems * (s_.pareto.points - 1 + j) / j
                        : subproblems * s_.pareto.points;
    }
    if (subproblems > StudyLimits::kParetoSubproblems) {
      r_.Error(t->get("points") ? t->get("points")->source() : t->source(),
               "[pareto]: " + std::to_string(num_objectives) + " objectives with points = " +
                   std::to_string(s_.pareto.points) + " make more than " +
                   std::to_string(StudyLimits::kParetoSubproblems) + " sub-problems; use fewer points");
    }
    Resolved("pareto").insert_or_assign("method", method);
    Resolved("pareto").insert_or_assign("points", s_.pareto.points);
  }

  // [[residual]]: evaluator, output, target and scale in the output's unit, settings.
  void ReadResiduals() {
    s_.objective = Metric{-1, -1, "sum_of_squares", DisplayUnit(Quantity::kDimensionless)};
    s_.maximize = false;
    const auto tables = r_.Tables(root_, "residual");
    toml::array* resolved = Resolved().get_as<toml::array>("residual");
    for (std::size_t k = 0; k < tables.size(); ++k) {
      const toml::table& t = *tables[k];
      const std::string what = "[[residual]] #" + std::to_string(k + 1);
      toml::table* rt = resolved && k < resolved->size() ? (*resolved)[k].as_table() : nullptr;
      auto ev = Use(t, what, {"evaluator", "output", "target", "scale"}, rt);
      auto target = r_.Number(t, "target", what, true);
      auto scale = r_.Number(t, "scale", what, false);
      if (scale && !(*scale > 0)) {
        r_.Error(t.get("scale")->source(), what + ": scale must be > 0, got " + Num(*scale));
        continue;
      }
      if (!ev || !target) continue;
      auto m = Output(*ev, t, what);
      if (!m) continue;
      if (rt && !scale) rt->insert_or_assign("scale", 1.0);
      s_.residuals.push_back({*m, *target * m->unit.to_si, scale.value_or(1.0) * m->unit.to_si});
    }
  }

  void ReadConstraints() {
    const auto tables = r_.Tables(root_, "constraint");
    toml::array* resolved = Resolved().get_as<toml::array>("constraint");
    for (std::size_t k = 0; k < tables.size(); ++k) {
      const toml::table& t = *tables[k];
      const std::string what = "[[constraint]] #" + std::to_string(k + 1);
      toml::table* rt = resolved && k < resolved->size() ? (*resolved)[k].as_table() : nullptr;
      auto ev = Use(t, what, {"evaluator", "output", "lower", "upper"}, rt);
      auto lo = r_.Number(t, "lower", what, false);
      auto hi = r_.Number(t, "upper", what, false);
      if (!lo && !hi) r_.Error(t.source(), what + " needs 'lower', 'upper' or both");
      if (lo && hi && *lo > *hi) {
        r_.Error(t.get("lower")->source(), what + ": lower = " + Num(*lo) + " > upper = " + Num(*hi));
        continue;
      }
      if (!ev) continue;
      auto m = Output(*ev, t, what);
      if (!m || (!lo && !hi)) continue;
      s_.constraints.push_back({*m, lo ? *lo * m->unit.to_si : -kInf, hi ? *hi * m->unit.to_si : kInf});
    }
  }

  void ReadSolvers() {
    const auto tables = r_.Tables(root_, "solver");
    if (tables.empty()) r_.Error(root_.source(), "missing [solver] (or [[solver]] tables): which back-end runs the study?");
    toml::node* rnode = Resolved().get("solver");
    for (std::size_t k = 0; k < tables.size(); ++k) {
      const toml::table& t = *tables[k];
      const std::string what = tables.size() == 1 ? "[solver]" : "[[solver]] #" + std::to_string(k + 1);
      r_.CheckKeys(t, what, {"backend", "xtol_rel", "ftol_rel", "ftol_abs", "max_evaluations", "max_time_s",
                             "constraint_tolerance", "finite_difference", "grid_points", "on_evaluation_failure",
                             "failure_penalty", "evaluation_retries",
                             "options", "samples", "scramble", "points_file", "local", "starts", "merge_tolerance"});
      SolverRun run;
      auto backend = r_.String(t, "backend", what, true);
      if (!backend) continue;
      run.backend = *backend;
      SolverOptions& o = run.options;
      o.xtol_rel = r_.Number(t, "xtol_rel", what, false).value_or(o.xtol_rel);
      o.ftol_rel = r_.Number(t, "ftol_rel", what, false).value_or(o.ftol_rel);
      o.ftol_abs = r_.Number(t, "ftol_abs", what, false).value_or(o.ftol_abs);
      o.max_evaluations =
          static_cast<int>(r_.Integer(t, "max_evaluations", what, 0, StudyLimits::kEvaluations).value_or(o.max_evaluations));
      o.max_time_seconds = r_.Number(t, "max_time_s", what, false).value_or(o.max_time_seconds);
      o.constraint_tolerance = r_.Number(t, "constraint_tolerance", what, false).value_or(o.constraint_tolerance);
      if (auto fd = r_.String(t, "finite_difference", what, false)) {
        if (*fd == "forward") {
          o.finite_difference = SolverOptions::FiniteDifference::kForward;
        } else if (*fd != "central") {
          r_.Error(t.get("finite_difference")->source(), what + ": finite_difference must be \"forward\" or \"central\", got \"" + *fd + "\"");
        }
      }
      if (auto policy = r_.String(t, "on_evaluation_failure", what, false)) {
        if (*policy == "skip") {
          o.on_failure = SolverOptions::OnFailure::kSkip;
        } else if (*policy == "penalty") {
          o.on_failure = SolverOptions::OnFailure::kPenalty;
        } else if (*policy != "abort") {
          r_.Error(t.get("on_evaluation_failure")->source(), what +
                   ": on_evaluation_failure must be \"abort\", \"skip\" or \"penalty\", got \"" + *policy + "\"");
        }
      }
      // In the objective's unit, like the objective: a value worse than any real one.
      if (auto penalty = r_.Number(t, "failure_penalty", what, false)) {
        if (o.on_failure != SolverOptions::OnFailure::kPenalty) {
          r_.Error(t.get("failure_penalty")->source(), what + ": failure_penalty needs on_evaluation_failure = \"penalty\"");
        }
        o.failure_penalty = *penalty * (s_.objective.label.empty() ? 1.0 : s_.objective.unit.to_si);
      } else if (o.on_failure == SolverOptions::OnFailure::kPenalty) {
        r_.Error(t.get("on_evaluation_failure")->source(),
                 what + ": on_evaluation_failure = \"penalty\" needs failure_penalty (the objective value a failed "
                        "evaluation counts as, in the objective's unit)");
      }
      o.evaluation_retries = static_cast<int>(r_.Integer(t, "evaluation_retries", what, 0, StudyLimits::kRetries).value_or(0));
      ReadBackendOptions(t, what, run);
      run.grid_points =
          static_cast<int>(r_.Integer(t, "grid_points", what, 2, StudyLimits::kEvaluations).value_or(run.grid_points));
      run.samples = static_cast<int>(r_.Integer(t, "samples", what, 1, StudyLimits::kEvaluations).value_or(run.samples));
      if (const toml::node* n = t.get("scramble")) {
        if (n->is_boolean()) {
          run.scramble = *n->value<bool>();
        } else {
          r_.Error(n->source(), what + ": scramble must be true or false");
        }
      }
      run.local = r_.String(t, "local", what, false).value_or("");
      run.starts = r_.String(t, "starts", what, false).value_or(run.starts);
      run.merge_tolerance = r_.Number(t, "merge_tolerance", what, false).value_or(run.merge_tolerance);
      std::optional<std::filesystem::path> points_path;
      if (auto file = r_.String(t, "points_file", what, false)) {
        points_path = std::filesystem::path(s_.file).parent_path() / *file;
        ReadPointsFile(*file, *points_path, t.get("points_file")->source(), run);
      }
      o.seed = s_.seed;
      std::string why;
      if (!o.IsValid(&why)) r_.Error(t.source(), what + ": " + why);
      CheckBackend(run, t, what);
      // "No limit" is the largest budget: what a run keeps in memory stays bounded.
      if (o.max_evaluations == 0) o.max_evaluations = static_cast<int>(StudyLimits::kEvaluations);
      if (toml::table* rt = rnode ? (rnode->is_table() ? rnode->as_table() : (*rnode->as_array())[k].as_table()) : nullptr) {
        rt->insert_or_assign("xtol_rel", o.xtol_rel);
        rt->insert_or_assign("ftol_rel", o.ftol_rel);
        rt->insert_or_assign("ftol_abs", o.ftol_abs);
        rt->insert_or_assign("max_evaluations", static_cast<std::int64_t>(o.max_evaluations));
        rt->insert_or_assign("max_time_s", o.max_time_seconds);
        rt->insert_or_assign("constraint_tolerance", o.constraint_tolerance);
        rt->insert_or_assign("on_evaluation_failure", o.on_failure == SolverOptions::OnFailure::kSkip      ? "skip"
                                                      : o.on_failure == SolverOptions::OnFailure::kPenalty ? "penalty"
                                                                                                           : "abort");
        rt->insert_or_assign("evaluation_retries", static_cast<std::int64_t>(o.evaluation_retries));
        rt->insert_or_assign("finite_difference",
                             o.finite_difference == SolverOptions::FiniteDifference::kForward ? "forward" : "central");
        // Absolute in the resolved study, which is read from the results folder on resume.
        if (points_path) rt->insert_or_assign("points_file", std::filesystem::absolute(*points_path).lexically_normal().string());
        const std::string& sampler = run.backend == "multistart" ? run.starts : run.backend;
        if (sampler == "grid") rt->insert_or_assign("grid_points", static_cast<std::int64_t>(run.grid_points));
        if (sampler == "lhs" || sampler == "sobol" || run.backend == "multistart") {
          rt->insert_or_assign("samples", static_cast<std::int64_t>(run.samples));
        }
        if (sampler == "sobol") rt->insert_or_assign("scramble", run.scramble);
        if (run.backend == "multistart") {
          rt->insert_or_assign("starts", run.starts);
          rt->insert_or_assign("merge_tolerance", run.merge_tolerance);
        }
      }
      s_.solvers.push_back(run);
    }
  }

  // `options = { name = value, ... }`: handed to the back-end, which checks them.
  void ReadBackendOptions(const toml::table& t, const std::string& what, SolverRun& run) {
    const toml::node* n = t.get("options");
    if (!n) return;
    const toml::table* opts = n->as_table();
    if (!opts) {
      r_.Error(n->source(), what + ": options must be a table, e.g. options = { tol = 1e-10 }");
      return;
    }
    for (auto&& [key, v] : *opts) {
      const std::string k(key.str());
      if (v.is_integer()) {
        run.options.backend_options[k] = *v.value<std::int64_t>();
      } else if (v.is_floating_point()) {
        if (auto d = r_.NumberNode(v, k, what + " options")) run.options.backend_options[k] = *d;
      } else if (v.is_string()) {
        run.options.backend_options[k] = std::string(*v.value<std::string_view>());
      } else {
        r_.Error(v.source(), what + ": option '" + k + "' must be a number or a string");
      }
    }
  }

  // `points_file`: `file` as written, `path` relative to the study file's folder. A regular
  // file of bounded size, read whole, then parsed.
  void ReadPointsFile(const std::string& file, const std::filesystem::path& path, const toml::source_region& at,
                      SolverRun& run) {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(path, ec)) {
      r_.Error(at, "points_file '" + file + "': " + path.string() +
                       (std::filesystem::exists(path, ec) ? " is not a regular file" : " does not exist"));
      return;
    }
    if (const auto size = std::filesystem::file_size(path, ec); ec || size > StudyLimits::kPointsFileBytes) {
      r_.Error(at, "points_file '" + file + "': " + path.string() + " has more than " +
                       std::to_string(StudyLimits::kPointsFileBytes) + " bytes");
      return;
    }
    std::ifstream in(path, std::ios::binary);
    std::ostringstream text;
    if (!(in && text << in.rdbuf())) {
      r_.Error(at, "points_file '" + file + "': cannot read " + path.string());
      return;
    }
    try {
      run.points = ParsePointsCsv(text.str(), s_.design, path.string());
    } catch (const std::invalid_argument& e) {
      r_.Error(at, e.what());
    }
  }

  // The problem's shape as the file states it: each [[constraint]] table an equality when
  // its lower and upper are the same number, an inequality otherwise.
  ProblemShape ShapeFromFile() const {
    ProblemShape shape;
    if (const toml::array* constraints = root_.get_as<toml::array>("constraint")) {
      for (const toml::node& c : *constraints) {
        const toml::table* t = c.as_table();
        if (!t) continue;
        const auto lo = t->get("lower") ? t->get("lower")->value<double>() : std::nullopt;
        const auto hi = t->get("upper") ? t->get("upper")->value<double>() : std::nullopt;
        ++(lo && hi && *lo == *hi ? shape.equality_constraints : shape.inequality_constraints);
      }
    }
    return shape;
  }

  // The back-end exists, is built in, and can handle this study's constraints and budget.
  void CheckBackend(const SolverRun& run, const toml::table& t, const std::string& what) {
    const toml::source_region& at = t.get("backend")->source();
    const bool multistart = run.backend == "multistart";
    const std::string& sampler = multistart ? run.starts : run.backend;
    if (multistart) {
      if (run.local.empty() || IsSamplingBackend(run.local) || run.local == "multistart") {
        r_.Error(at, what + ": multistart needs local = \"<back-end>\", an optimiser such as \"nlopt:LN_COBYLA\" or \"ipopt\"");
        return;
      }
      if (!IsSamplingBackend(run.starts)) {
        r_.Error(t.get("starts") ? t.get("starts")->source() : at,
                 what + ": starts must be \"grid\", \"lhs\", \"sobol\" or \"points\", got \"" + run.starts + "\"");
        return;
      }
    }
    if (sampler == "points" && !t.get("points_file")) {
      r_.Error(at, what + ": \"points\" needs points_file = \"<file>.csv\"");
    }
    if (!(run.merge_tolerance >= 0)) r_.Error(at, what + ": merge_tolerance must be >= 0");
    SolverCapabilities caps;
    try {
      caps = BackendCapabilities(multistart ? run.local : run.backend);
    } catch (const BackendUnavailableError& e) {
      r_.Error(at, e.what(), /*unavailable=*/true);
      return;
    } catch (const std::exception& e) {
      r_.Error(at, e.what());
      return;
    }
    if (const std::string why = CheckBackendOptions(multistart ? run.local : run.backend, run.options.backend_options);
        !why.empty()) {
      r_.Error(t.get("options") ? t.get("options")->source() : at, what + ": " + why);
    }
    // The one capability check (solvers/), on the constraints as the file states them, so
    // that a constraint with an error of its own still counts.
    for (const std::string& why : ExplainUnsupported(caps, ShapeFromFile(), run.options)) {
      const bool failures = why.find("on_evaluation_failure") != std::string::npos;
      r_.Error(failures && t.get("on_evaluation_failure") ? t.get("on_evaluation_failure")->source() : at,
               what + ": back-end '" + (multistart ? run.local : run.backend) + "' " + why);
    }
    // What the sampler (or the multi-start) makes must fit the budget, checked here as the
    // run would refuse it.
    const long long budget = run.options.max_evaluations > 0 ? run.options.max_evaluations : StudyLimits::kEvaluations;
    const std::string budget_text = run.options.max_evaluations > 0
                                        ? "max_evaluations = " + std::to_string(run.options.max_evaluations)
                                        : "the limit of " + std::to_string(StudyLimits::kEvaluations) + " evaluations";
    if (sampler == "grid") {
      double nodes = 1;  // counted without making the axes, in floating point: no overflow
      try {
        for (const auto& d : s_.design) {
          if (d.upper > d.lower) {
            nodes *= GridAxisSize(d.lower, d.upper, d.grid_step.value_or((d.upper - d.lower) / (run.grid_points - 1)));
          }
        }
      } catch (const std::exception& e) {
        r_.Error(at, what + ": " + e.what());
        return;
      }
      if (nodes > static_cast<double>(budget)) {
        r_.Error(at, what + ": the grid has " + Num(nodes) + " nodes, more than " + budget_text +
                         "; raise max_evaluations or coarsen grid_step");
      }
    }
    const long long points = sampler == "points"                        ? run.points.rows()
                             : sampler == "lhs" || sampler == "sobol" ? run.samples
                                                                      : 0;
    if (points > budget) {
      r_.Error(at, what + ": " + std::to_string(points) + (multistart ? " starts" : " points") + " are more than " +
                       budget_text + (multistart ? " (each start needs at least one evaluation)" : ""));
    }
  }

  void ReadReference() {
    const toml::table* t = r_.Table(root_, "reference", false);
    if (!t) return;
    ReferencePoint ref;
    ref.label = r_.String(*t, "label", "[reference]", false).value_or("reference");
    std::vector<std::string> allowed{"label"};
    for (const auto& d : s_.design) allowed.push_back(d.name);
    r_.CheckKeys(*t, "[reference]", allowed);
    for (const auto& d : s_.design) {
      auto v = r_.Number(*t, d.name, "[reference]", true);
      if (!v) return;
      if (!InPhysicalRange(d.parameter, *v * d.unit.to_si, t->get(d.name)->source(), d.name, d.unit)) return;
      ref.x.push_back(*v * d.unit.to_si);
    }
    s_.reference = ref;
  }

  // "evaluator.output_unit" against the evaluators in use (or a default instance).
  std::optional<Metric> MetricByLabel(const std::string& label, const toml::source_region& at) {
    const auto dot = label.find('.');
    if (dot == std::string::npos) {
      r_.Error(at, "metric '" + label + "' must be written evaluator.output, e.g. manipulability.mu_max");
      return std::nullopt;
    }
    const std::string ev_name = label.substr(0, dot);
    std::vector<int> uses;
    for (std::size_t i = 0; i < s_.evaluators.size(); ++i) {
      if (s_.evaluators[i].spec->name == ev_name) uses.push_back(static_cast<int>(i));
    }
    if (uses.size() > 1) {
      r_.Error(at, "metric '" + label + "' is ambiguous: evaluator " + ev_name + " is used with different settings");
      return std::nullopt;
    }
    if (uses.empty()) {
      const EvaluatorSpec* spec = FindEvaluator(ev_name);
      if (!spec || spec->problem_kind != s_.problem->kind) {
        r_.Error(at, "metric '" + label + "': unknown evaluator '" + ev_name + "' for problem " + s_.problem->kind);
        return std::nullopt;
      }
      s_.evaluators.push_back({spec, spec->Defaults(), spec->Make(spec->Defaults())});
      uses.push_back(static_cast<int>(s_.evaluators.size() - 1));
    }
    const Evaluator& e = *s_.evaluators[uses[0]].evaluator;
    const UnitName un = SplitUnitName(label.substr(dot + 1));
    const int idx = e.OutputIndex(un.base);
    if (idx < 0 || e.outputs()[idx].quantity != un.unit.quantity) {
      std::vector<std::string> valid;
      for (const auto& o : e.outputs()) valid.push_back(ev_name + "." + AcceptedSpellings(o.name, o.quantity));
      r_.Error(at, "unknown metric '" + label + "'; valid: " + Join(valid));
      return std::nullopt;
    }
    return Metric{uses[0], idx, label, un.unit};
  }

  void ReadComparison() {
    const toml::table* t = r_.Table(root_, "comparison", false);
    if (!t) {
      // A multi-objective study compares the reference in its own objectives.
      if (s_.reference) s_.dominance = s_.objectives;
      return;
    }
    r_.CheckKeys(*t, "[comparison]", {"maximize", "minimize", "maximise", "minimise"});
    if (!s_.reference) r_.Error(t->source(), "[comparison] compares designs with the [reference] design: add [reference]");
    for (const char* key : {"maximize", "minimize", "maximise", "minimise"}) {
      const toml::node* n = t->get(key);
      if (!n) continue;
      const toml::array* a = n->as_array();
      if (!a) {
        r_.Error(n->source(), std::string("[comparison] ") + key + " must be an array of metric names");
        continue;
      }
      for (const toml::node& e : *a) {
        if (!e.is_string()) {
          r_.Error(e.source(), std::string("[comparison] ") + key + " entries must be strings like \"manipulability.mu_max\"");
          continue;
        }
        if (auto m = MetricByLabel(std::string(*e.value<std::string_view>()), e.source())) {
          s_.dominance.emplace_back(*m, std::string(key).rfind("maxim", 0) == 0);
        }
      }
    }
  }

  void CollectMetrics() {
    for (std::size_t i = 0; i < s_.evaluators.size(); ++i) {
      const Evaluator& e = *s_.evaluators[i].evaluator;
      const std::string prefix = Prefix(static_cast<int>(i));
      for (int k = 0; k < e.num_outputs(); ++k) {
        const Unit u = DisplayUnit(e.outputs()[k].quantity);
        s_.metrics.push_back({static_cast<int>(i), k, prefix + "." + WithUnit(e.outputs()[k].name, u), u});
      }
    }
  }

  toml::table& Resolved(const std::string& table) { return *s_.resolved.get_as<toml::table>(table); }
  toml::table& Resolved() { return s_.resolved; }

  Reader& r_;
  const toml::table& root_;
  Study& s_;
  const toml::table* problem_table_ = nullptr;
  bool design_failed_ = false;
};

// [sweep]: fixed [problem] parameters, each with the values to run the study at.
struct SweepAxis {
  std::string key;
  std::vector<double> values;
  // A valid value to check the rest of the study with when the sweep has errors: the first
  // value in range, or the parameter's lower bound; none for a key that is no parameter.
  std::optional<double> probe;
  bool setting = false;  // an evaluator or analysis setting, not a [problem] parameter
};

// A swept key must be a parameter of the problem, in its unit and physical range, or a
// one-number setting of an evaluator or analysis the study uses, within its declared
// range; said here, at the [sweep] line, rather than once per expanded study.
void CheckSweptKey(Reader& r, const toml::table& root, const toml::source_region& at, SweepAxis& axis) {
  const toml::table* problem = root.get_as<toml::table>("problem");
  const toml::node* kind = problem ? problem->get("kind") : nullptr;
  const ProblemSpec* spec = kind && kind->is_string() ? FindProblem(*kind->value<std::string>()) : nullptr;
  if (!spec) return;  // the study's own checks say what is wrong with [problem]
  const UnitName un = SplitUnitName(axis.key);
  const int idx = spec->IndexOf(un.base);
  if (idx < 0) {
    const SettingSpec* setting = nullptr;
    const auto tables = SettingTables(root, axis.key, &setting);
    if (tables.empty()) {
      std::vector<std::string> valid;
      for (const auto& p : spec->parameters) valid.push_back(AcceptedSpellings(p.name, p.quantity));
      r.Error(at, "[sweep]: '" + axis.key + "' is neither a parameter of " + spec->kind +
                      " nor a one-number setting of an evaluator or analysis this study uses; parameters: " + Join(valid));
      return;
    }
    for (const toml::table* t : tables) {
      if (t->contains(axis.key)) {
        r.Error(t->get(axis.key)->source(), "[sweep]: '" + axis.key + "' is also set here; a swept setting takes its "
                                                                      "values from [sweep] only");
      }
    }
    for (double v : axis.values) {
      if (const std::string why = SettingProblem(*setting, {v * un.unit.to_si}, un.unit); !why.empty()) {
        r.Error(at, "[sweep]: '" + axis.key + "' = " + Num(v) + ": " + why);
      } else if (!axis.probe) {
        axis.probe = v;
      }
    }
    axis.setting = true;
    return;
  }
  const ParameterSpec& p = spec->parameters[idx];
  if (un.unit.quantity != p.quantity) {
    r.Error(at, "[sweep]: '" + axis.key + "': parameter '" + p.name + "' is " + std::string(QuantityName(p.quantity)) +
                    "; write it as " + AcceptedSpellings(p.name, p.quantity));
    return;
  }
  for (double v : axis.values) {
    const double si = v * un.unit.to_si;
    if (si < p.lower - 1e-12 || si > p.upper + 1e-12) {
      r.Error(at, "[sweep]: '" + axis.key + "' = " + Num(v) + " is outside the range of " + p.name + ", [" +
                      Num(p.lower / un.unit.to_si) + ", " + Num(p.upper / un.unit.to_si) + "]");
    } else if (!axis.probe) {
      axis.probe = v;
    }
  }
  if (!axis.probe) axis.probe = p.lower / un.unit.to_si;
}

std::vector<SweepAxis> ReadSweep(Reader& r, const toml::table& root) {
  std::vector<SweepAxis> axes;
  const toml::table* sweep = r.Table(root, "sweep", false);
  if (!sweep) return axes;
  const toml::table* problem = root.get_as<toml::table>("problem");
  long long combinations = 1;
  for (auto&& [key, node] : *sweep) {
    const std::string k(key.str());
    const std::string what = "[sweep] " + k;
    SweepAxis axis{k, {}, std::nullopt};
    if (problem && problem->contains(k)) {
      r.Error(key.source(), what + ": '" + k + "' is also set in [problem]; a swept parameter takes its values from [sweep] only");
    }
    if (const toml::array* list = node.as_array()) {
      for (const toml::node& v : *list) {
        if (auto x = r.NumberNode(v, k, "[sweep]")) axis.values.push_back(*x);
      }
      if (list->empty()) r.Error(node.source(), what + ": the list of values is empty");
    } else if (const toml::table* range = node.as_table()) {
      r.CheckKeys(*range, what, {"from", "to", "step"});
      const auto from = r.Number(*range, "from", what, true), to = r.Number(*range, "to", what, true),
                 step = r.Number(*range, "step", what, true);
      if (from && to && step) {
        if (!(*step > 0) || *to < *from) {
          r.Error(node.source(), what + ": needs from <= to and step > 0, got from = " + Num(*from) + ", to = " + Num(*to) +
                                     ", step = " + Num(*step));
        } else if ((*to - *from) / *step > 10000) {
          r.Error(node.source(), what + ": more than 10000 values; use a larger step");
        } else {
          // The end is included when the steps reach it (to within rounding).
          for (long long i = 0; *from + static_cast<double>(i) * *step <= *to + 1e-9 * *step; ++i) {
            axis.values.push_back(*from + static_cast<double>(i) * *step);
          }
        }
      }
    } else {
      r.Error(node.source(), what + " must be a list of numbers [v1, v2, ...] or a range {from = ..., to = ..., step = ...}");
    }
    CheckSweptKey(r, root, key.source(), axis);
    // Saturated: five keys of 10,000 values must not wrap around.
    combinations = std::min<long long>(StudyLimits::kStudies + 1,
                                       combinations * static_cast<long long>(std::max<std::size_t>(1, axis.values.size())));
    axes.push_back(std::move(axis));
  }
  if (axes.empty()) r.Error(sweep->source(), "[sweep] is empty: name a [problem] parameter or a setting, and its values");
  if (combinations > StudyLimits::kStudies) {
    r.Error(sweep->source(), "[sweep] makes more than " + std::to_string(StudyLimits::kStudies) + " studies");
  }
  return axes;
}

std::string SweepName(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

Study Build(Reader& reader, const toml::table& root, const std::string& file_name) {
  Study s;
  s.file = file_name;
  s.resolved = root;
  StudyBuilder(reader, root, s).Build();
  return s;
}

}  // namespace

Eigen::MatrixXd ParsePointsCsv(std::string_view text, const std::vector<DesignVariable>& design,
                               const std::string& file_name) {
  auto fail = [&](int line, const std::string& what) {
    throw std::invalid_argument(file_name + ":" + std::to_string(line) + ": " + what);
  };
  auto trim = [](std::string_view c) {
    const auto b = c.find_first_not_of(" \t\r");
    return b == std::string_view::npos ? std::string_view() : c.substr(b, c.find_last_not_of(" \t\r") - b + 1);
  };
  auto split = [&](std::string_view line) {
    std::vector<std::string_view> cells;
    for (std::size_t at = 0;;) {
      const std::size_t comma = line.find(',', at);
      cells.push_back(trim(line.substr(at, comma == std::string_view::npos ? std::string_view::npos : comma - at)));
      if (comma == std::string_view::npos) return cells;
      at = comma + 1;
    }
  };
  std::vector<std::string_view> lines;
  for (std::size_t at = 0; at < text.size();) {
    const std::size_t end = std::min(text.find('\n', at), text.size());
    lines.push_back(text.substr(at, end - at));
    at = end + 1;
  }
  if (lines.empty()) fail(1, "empty: the header must name every design variable");
  const std::vector<std::string_view> header = split(lines[0]);
  std::vector<std::size_t> column;
  for (const DesignVariable& d : design) {
    const auto it = std::find(header.begin(), header.end(), d.name);
    if (it == header.end()) fail(1, "no column '" + d.name + "' (the header must name every design variable)");
    column.push_back(static_cast<std::size_t>(it - header.begin()));
  }
  std::vector<std::vector<double>> rows;
  for (std::size_t k = 1; k < lines.size(); ++k) {
    const int line_no = static_cast<int>(k + 1);
    if (trim(lines[k]).empty()) continue;
    if (static_cast<std::int64_t>(rows.size()) >= StudyLimits::kEvaluations) {
      fail(line_no, "more than " + std::to_string(StudyLimits::kEvaluations) + " designs");
    }
    const std::vector<std::string_view> cells = split(lines[k]);
    std::vector<double> x;
    for (std::size_t i = 0; i < column.size(); ++i) {
      const DesignVariable& d = design[i];
      double v = std::nan("");
      if (column[i] < cells.size()) {
        const std::string_view c = cells[column[i]];
        const auto r = std::from_chars(c.data(), c.data() + c.size(), v);
        if (r.ec != std::errc() || r.ptr != c.data() + c.size()) v = std::nan("");
      }
      if (!std::isfinite(v) || v < d.lower / d.unit.to_si - 1e-12 || v > d.upper / d.unit.to_si + 1e-12) {
        fail(line_no, d.name + " must be a finite number in [" + Num(d.lower / d.unit.to_si) + ", " +
                          Num(d.upper / d.unit.to_si) + "]");
      }
      x.push_back(std::clamp(v * d.unit.to_si, d.lower, d.upper));
    }
    rows.push_back(std::move(x));
  }
  if (rows.empty()) throw std::invalid_argument(file_name + ": no designs after the header");
  Eigen::MatrixXd points(static_cast<Eigen::Index>(rows.size()), static_cast<Eigen::Index>(design.size()));
  for (std::size_t k = 0; k < rows.size(); ++k) {
    for (std::size_t i = 0; i < rows[k].size(); ++i) points(static_cast<Eigen::Index>(k), static_cast<Eigen::Index>(i)) = rows[k][i];
  }
  return points;
}

std::vector<Study> ParseStudies(std::string_view text, const std::string& file_name) {
  if (text.size() > StudyLimits::kFileBytes) {
    throw StudyError({file_name + ": " + std::to_string(text.size()) + " bytes: a study file has at most " +
                      std::to_string(StudyLimits::kFileBytes) + " (docs/study-format.md, limits)"});
  }
  CheckTomlShape(text, file_name);
  Reader reader(file_name);
  toml::table root;
  try {
    root = toml::parse(text, file_name);
  } catch (const toml::parse_error& e) {
    reader.Error(e.source(), std::string("malformed TOML: ") + std::string(e.description()));
    throw StudyError(reader.issues());
  }
  const std::vector<SweepAxis> axes = ReadSweep(reader, root);
  if (!reader.issues().empty()) {
    // Every error of the file at once: the rest of the study too, checked at valid values.
    root.erase("sweep");
    if (toml::table* problem = root.get_as<toml::table>("problem")) {
      for (const SweepAxis& a : axes) {
        if (a.probe && !a.setting && !problem->contains(a.key)) problem->insert_or_assign(a.key, *a.probe);
      }
    }
    std::vector<std::string> issues = reader.issues();
    Reader rest(file_name);
    Build(rest, root, file_name);
    for (const auto& issue : rest.issues()) {
      if (std::find(issues.begin(), issues.end(), issue) == issues.end()) issues.push_back(issue);
    }
    throw StudyError(issues, 0);
  }
  if (axes.empty()) {
    Study s = Build(reader, root, file_name);
    if (!reader.issues().empty()) throw StudyError(reader.issues(), reader.unavailable());
    return {std::move(s)};
  }
  // One study per combination, the last key varying fastest; each is the file with the
  // values put into [problem] and named "<name>.<key>-<value>...".
  std::vector<Study> studies;
  std::vector<std::size_t> at(axes.size(), 0);
  std::set<std::string> seen;
  std::vector<std::string> issues;
  int unavailable = 0;
  // The values go into the parsed document itself, not a copy: toml++ copies drop the
  // source positions that every error message gives.
  root.erase("sweep");
  toml::table* problem = root.get_as<toml::table>("problem");
  toml::table* study = root.get_as<toml::table>("study");
  const toml::node* name_node = study ? study->get("name") : nullptr;
  const std::string base = name_node && name_node->is_string() ? *name_node->value<std::string>() : "";
  for (bool more = true; more;) {
    std::string suffix;
    for (std::size_t i = 0; i < axes.size(); ++i) {
      const double v = axes[i].values[at[i]];
      if (!axes[i].setting) {
        if (problem) problem->insert_or_assign(axes[i].key, v);
      } else {
        const SettingSpec* setting = nullptr;
        for (toml::table* t : SettingTables(root, axes[i].key, &setting)) t->insert_or_assign(axes[i].key, v);
      }
      suffix += "." + axes[i].key + "-" + SweepName(v);
    }
    if (!base.empty()) study->insert_or_assign("name", base + suffix);
    Reader r(file_name);
    Study s = Build(r, root, file_name);
    for (std::size_t i = 0; i < axes.size(); ++i) s.swept.emplace_back(axes[i].key, axes[i].values[at[i]]);
    for (const auto& issue : r.issues()) {
      if (seen.insert(issue).second) issues.push_back(issue + " (in study " + base + suffix + ")");
    }
    unavailable = std::max(unavailable, r.unavailable());
    studies.push_back(std::move(s));
    more = false;
    for (std::size_t i = axes.size(); i-- > 0;) {
      if (++at[i] < axes[i].values.size()) {
        more = true;
        break;
      }
      at[i] = 0;
    }
  }
  if (!issues.empty()) throw StudyError(issues, unavailable);
  return studies;
}

std::string ResolvedText(const toml::table& resolved) {
  std::ostringstream rendered;
  rendered << resolved;
  const std::string text = rendered.str();
  std::string out;
  out.reserve(text.size());
  char quote = 0;  // inside a string: the quote that ends it
  for (std::size_t i = 0; i < text.size();) {
    const char c = text[i];
    if (quote) {
      out += c;
      if (c == '\\' && quote == '"' && i + 1 < text.size()) out += text[++i];
      else if (c == quote) quote = 0;
      ++i;
      continue;
    }
    if (c == '"' || c == '\'') {
      quote = c;
      out += c;
      ++i;
      continue;
    }
    // A number that starts here (not inside a key or a word): its shortest round-trip form.
    const bool starts = (std::isdigit(static_cast<unsigned char>(c)) || c == '-') &&
                        (i == 0 || std::string_view(" =[,\t").find(text[i - 1]) != std::string_view::npos);
    if (starts) {
      std::size_t end = i + 1;
      while (end < text.size() && std::string_view("0123456789.eE+-").find(text[end]) != std::string_view::npos) ++end;
      const std::string token = text.substr(i, end - i);
      double v = 0;
      const auto r = std::from_chars(token.data(), token.data() + token.size(), v);
      if (token.find_first_of(".eE") != std::string::npos && r.ec == std::errc() && r.ptr == token.data() + token.size()) {
        char buf[32];
        const auto w = std::to_chars(buf, buf + sizeof buf, v);
        std::string shortest(buf, w.ptr);
        if (shortest.find_first_of(".eEn") == std::string::npos) shortest += ".0";  // stays a float
        out += shortest;
      } else {
        out += token;
      }
      i = end;
      continue;
    }
    out += c;
    ++i;
  }
  return out;
}

std::vector<Study> LoadStudies(const std::filesystem::path& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    throw StudyError({path.string() + ": cannot open the study file (" +
                      (std::filesystem::exists(path, ec) ? "not a regular file" : "no such file") + ")"});
  }
  if (const auto size = std::filesystem::file_size(path, ec); !ec && size > StudyLimits::kFileBytes) {
    throw StudyError({path.string() + ": " + std::to_string(size) + " bytes: a study file has at most " +
                      std::to_string(StudyLimits::kFileBytes) + " (docs/study-format.md, limits)"});
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw StudyError({path.string() + ": cannot open the study file"});
  std::ostringstream text;
  text << in.rdbuf();
  return ParseStudies(text.str(), path.string());
}

namespace {
Study Single(std::vector<Study> studies, const std::string& file_name) {
  if (studies.size() != 1) {
    throw StudyError({file_name + ": its [sweep] makes " + std::to_string(studies.size()) +
                      " studies; run them with `rehabopt batch " + file_name + "`, or one with --sweep-point K"});
  }
  return std::move(studies.front());
}
}  // namespace

Study ParseStudy(std::string_view text, const std::string& file_name) {
  return Single(ParseStudies(text, file_name), file_name);
}

Study LoadStudy(const std::filesystem::path& path) { return Single(LoadStudies(path), path.string()); }

}  // namespace rehabopt
