// TOML text to StudySpec: the one place that reads toml++ nodes. What the schema fixes (a
// table's keys, their types, fixed integer ranges) is checked here, at its line; what
// depends on the study (a parameter's name, a setting's type) is left to the builder.
#include <algorithm>
#include <cmath>
#include <limits>

#include <toml++/toml.h>

#include "engine/study.hpp"
#include "engine/study_reader.hpp"

namespace rehabopt::study_loading {
namespace {

Where WhereOf(const toml::source_region& s) { return {s.begin.line, s.begin.column}; }

SpecValue ValueOf(const toml::node& n);

// The entries of a table in the order of the file (a toml++ table iterates by name),
// those in `skip` left out.
std::vector<SpecEntry> EntriesOf(const toml::table& t, const std::vector<std::string>& skip = {}) {
  std::vector<SpecEntry> entries;
  for (auto&& [key, node] : t) {
    if (std::find(skip.begin(), skip.end(), key.str()) != skip.end()) continue;
    entries.push_back({std::string(key.str()), WhereOf(key.source()), ValueOf(node)});
  }
  std::stable_sort(entries.begin(), entries.end(), [](const SpecEntry& a, const SpecEntry& b) {
    return std::pair(a.key_at.line, a.key_at.column) < std::pair(b.key_at.line, b.key_at.column);
  });
  return entries;
}

SpecValue ValueOf(const toml::node& n) {
  SpecValue v;
  v.at = WhereOf(n.source());
  if (const auto* i = n.as_integer()) {
    v.type = SpecValue::Type::kInteger;
    v.integer = i->get();
    v.number = static_cast<double>(v.integer);
  } else if (const auto* f = n.as_floating_point()) {
    v.type = SpecValue::Type::kFloat;
    v.number = f->get();
  } else if (const auto* s = n.as_string()) {
    v.type = SpecValue::Type::kString;
    v.text = s->get();
  } else if (const auto* b = n.as_boolean()) {
    v.type = SpecValue::Type::kBoolean;
    v.boolean = b->get();
  } else if (const auto* a = n.as_array()) {
    v.type = SpecValue::Type::kArray;
    for (const toml::node& e : *a) v.items.push_back(ValueOf(e));
  } else if (const auto* t = n.as_table()) {
    v.type = SpecValue::Type::kTable;
    v.entries = EntriesOf(*t);
  }
  return v;  // dates and times: kOther, which no key takes
}

class SpecReader {
 public:
  SpecReader(Reader& r, const toml::table& root) : r_(r), root_(root) {}

  StudySpec Read() {
    spec_.at = WhereOf(root_.source());
    CheckKeys(root_, "the study file",
              {"study", "problem", "design", "objective", "residual", "constraint", "solver", "reference",
               "comparison", "pareto", "analysis", "verification", "run", "sweep", "requirements"});
    if (const toml::table* t = Table(root_, "study", true)) ReadStudy(*t);
    if (const toml::table* t = Table(root_, "problem", true)) {
      ProblemSection& p = spec_.problem.emplace();
      p.at = WhereOf(t->source());
      p.kind = String(*t, "kind", "[problem]", true);
      p.values = EntriesOf(*t, {"kind"});
    }
    if (const toml::table* t = Table(root_, "sweep", false)) ReadSweep(*t);
    if (const toml::table* t = Table(root_, "requirements", false)) {
      RequirementsSection& q = spec_.requirements.emplace();
      q.at = WhereOf(t->source());
      q.values = EntriesOf(*t);
    }
    ReadDesign();
    ReadEvaluatorTables();
    ReadSolvers();
    ReadOptionalTables();
    return std::move(spec_);
  }

 private:
  void CheckKeys(const toml::table& t, const std::string& what, const std::vector<std::string>& allowed) {
    for (auto&& [key, node] : t) {
      if (std::find(allowed.begin(), allowed.end(), key.str()) == allowed.end()) {
        r_.Error(WhereOf(key.source()), "unknown key '" + std::string(key.str()) + "' in " + what +
                                            "; valid keys: " + Join(allowed));
      }
    }
  }

  const toml::table* Table(const toml::table& root, const std::string& key, bool required) {
    const toml::node* n = root.get(key);
    if (!n) {
      if (required) r_.Error(WhereOf(root.source()), "missing table [" + key + "]");
      return nullptr;
    }
    if (!n->is_table()) {
      r_.Error(WhereOf(n->source()), "'" + key + "' must be a table [" + key + "]");
      return nullptr;
    }
    return n->as_table();
  }

  // A table or an array of tables ([[key]]), as a list; `out` says which it was.
  template <typename T>
  std::vector<const toml::table*> Tables(const std::string& key, SpecTables<T>& out) {
    std::vector<const toml::table*> tables;
    const toml::node* n = root_.get(key);
    if (!n) return tables;
    out.at = WhereOf(n->source());
    if (n->is_table()) {
      tables.push_back(n->as_table());
    } else if (n->is_array_of_tables()) {
      out.array = true;
      for (const toml::node& e : *n->as_array()) tables.push_back(e.as_table());
    } else {
      r_.Error(WhereOf(n->source()), "'" + key + "' must be a table [" + key + "] or tables [[" + key + "]]");
    }
    return tables;
  }

  std::optional<Written<std::string>> String(const toml::table& t, const std::string& key, const std::string& what,
                                             bool required) {
    const toml::node* n = t.get(key);
    if (!n) {
      if (required) r_.Error(WhereOf(t.source()), "missing key '" + key + "' in " + what);
      return std::nullopt;
    }
    if (!n->is_string()) {
      r_.Error(WhereOf(n->source()), "key '" + key + "' in " + what + " must be a string");
      return std::nullopt;
    }
    return Written<std::string>{std::string(*n->value<std::string_view>()), WhereOf(n->source())};
  }

  std::optional<Written<double>> Number(const toml::table& t, const std::string& key, const std::string& what,
                                        bool required) {
    const toml::node* n = t.get(key);
    if (!n) {
      if (required) r_.Error(WhereOf(t.source()), "missing key '" + key + "' in " + what);
      return std::nullopt;
    }
    const SpecValue v = ValueOf(*n);
    const auto x = r_.Number(v, key, what);
    if (!x) return std::nullopt;
    return Written<double>{*x, v.at};
  }

  std::optional<Written<std::int64_t>> Integer(const toml::table& t, const std::string& key, const std::string& what,
                                               std::int64_t min_value, std::int64_t max_value) {
    const toml::node* n = t.get(key);
    if (!n) return std::nullopt;
    const SpecValue v = ValueOf(*n);
    const auto x = r_.Integer(v, key, what, min_value, max_value);
    if (!x) return std::nullopt;
    return Written<std::int64_t>{*x, v.at};
  }

  void ReadStudy(const toml::table& t) {
    StudySection& s = spec_.study.emplace();
    s.at = WhereOf(t.source());
    CheckKeys(t, "[study]", {"name", "description", "seed"});
    s.name = String(t, "name", "[study]", true);
    s.description = String(t, "description", "[study]", false);
    s.seed = Integer(t, "seed", "[study]", 0, std::numeric_limits<std::int64_t>::max());
  }

  // [sweep]: in the order of the file (the last key varies fastest); [sweep.solver]'s keys
  // as "solver.<key>". The values are read by the sweep (engine/study_sweep.cpp).
  void ReadSweep(const toml::table& t) {
    SweepSection& s = spec_.sweep.emplace();
    s.at = WhereOf(t.source());
    for (SpecEntry& e : EntriesOf(t)) {
      if (e.key == "solver" && e.value.type == SpecValue::Type::kTable && !FindEntry(e.value.entries, "from")) {
        for (SpecEntry& inner : e.value.entries) {
          inner.key = "solver." + inner.key;
          s.keys.push_back(std::move(inner));
        }
      } else {
        s.keys.push_back(std::move(e));
      }
    }
  }

  void ReadDesign() {
    const auto tables = Tables("design", spec_.design);
    for (std::size_t k = 0; k < tables.size(); ++k) {
      const toml::table& t = *tables[k];
      const std::string what = "[[design]] #" + std::to_string(k + 1);
      DesignSection& d = spec_.design.items.emplace_back();
      d.at = WhereOf(t.source());
      CheckKeys(t, what, {"name", "lower", "upper", "initial", "grid_step"});
      d.name = String(t, "name", what, true);
      d.lower = Number(t, "lower", what, true);
      d.upper = Number(t, "upper", what, true);
      d.initial = Number(t, "initial", what, false);
      d.grid_step = Number(t, "grid_step", what, false);
    }
  }

  // Each [[name]] table (or [name]) that names an evaluator: evaluator and output, the keys
  // `own` reads, and the others as the evaluator's settings, which the builder checks
  // against its declarations. `single`: a lone table is "[name]", not "[[name]] #1".
  template <typename T, typename Own>
  void ReadEvaluatorTables(const std::string& name, SpecTables<T>& out, bool single,
                           std::vector<std::string> own_keys, Own own) {
    own_keys.insert(own_keys.end(), {"evaluator", "output"});
    const auto tables = Tables(name, out);
    for (std::size_t k = 0; k < tables.size(); ++k) {
      const toml::table& t = *tables[k];
      const std::string what = single && tables.size() == 1 ? "[" + name + "]" : "[[" + name + "]] #" + std::to_string(k + 1);
      T& item = out.items.emplace_back();
      item.at = WhereOf(t.source());
      item.evaluator = String(t, "evaluator", what, true);
      item.output = String(t, "output", what, true);
      item.settings = EntriesOf(t, own_keys);
      own(t, what, item);
    }
  }

  void ReadEvaluatorTables() {
    ReadEvaluatorTables("objective", spec_.objective, true, {"sense"},
                        [&](const toml::table& t, const std::string& what, ObjectiveSection& o) {
                          o.sense = String(t, "sense", what, true);
                        });
    ReadEvaluatorTables("residual", spec_.residual, false, {"target", "scale"},
                        [&](const toml::table& t, const std::string& what, ResidualSection& r) {
                          r.target = Number(t, "target", what, true);
                          r.scale = Number(t, "scale", what, false);
                        });
    ReadEvaluatorTables("constraint", spec_.constraint, false, {"lower", "upper"},
                        [&](const toml::table& t, const std::string& what, ConstraintSection& c) {
                          c.lower = Number(t, "lower", what, false);
                          c.upper = Number(t, "upper", what, false);
                        });
    const auto analyses = Tables("analysis", spec_.analysis);
    for (std::size_t k = 0; k < analyses.size(); ++k) {
      AnalysisSection& a = spec_.analysis.items.emplace_back();
      a.at = WhereOf(analyses[k]->source());
      a.kind = String(*analyses[k], "kind", "[[analysis]] #" + std::to_string(k + 1), true);
      a.settings = EntriesOf(*analyses[k], {"kind"});
    }
  }

  void ReadSolvers() {
    const auto tables = Tables("solver", spec_.solver);
    for (std::size_t k = 0; k < tables.size(); ++k) {
      const toml::table& t = *tables[k];
      const std::string what = tables.size() == 1 ? "[solver]" : "[[solver]] #" + std::to_string(k + 1);
      SolverSection& s = spec_.solver.items.emplace_back();
      s.at = WhereOf(t.source());
      CheckKeys(t, what, {"backend", "xtol_rel", "ftol_rel", "ftol_abs", "max_evaluations", "max_time_s",
                          "constraint_tolerance", "finite_difference", "grid_points", "on_evaluation_failure",
                          "failure_penalty", "evaluation_retries", "options", "designs", "samples", "scramble",
                          "points_file", "local", "starts", "merge_tolerance"});
      s.backend = String(t, "backend", what, true);
      s.xtol_rel = Number(t, "xtol_rel", what, false);
      s.ftol_rel = Number(t, "ftol_rel", what, false);
      s.ftol_abs = Number(t, "ftol_abs", what, false);
      // The counts a [sweep.solver] may set are range-checked by the builder, which sees
      // the swept values too.
      constexpr auto kMin = std::numeric_limits<std::int64_t>::min(), kMax = std::numeric_limits<std::int64_t>::max();
      s.max_evaluations = Integer(t, "max_evaluations", what, kMin, kMax);
      s.max_time_s = Number(t, "max_time_s", what, false);
      s.constraint_tolerance = Number(t, "constraint_tolerance", what, false);
      s.finite_difference = String(t, "finite_difference", what, false);
      s.on_evaluation_failure = String(t, "on_evaluation_failure", what, false);
      s.failure_penalty = Number(t, "failure_penalty", what, false);
      s.evaluation_retries = Integer(t, "evaluation_retries", what, kMin, kMax);
      s.grid_points = Integer(t, "grid_points", what, kMin, kMax);
      // `designs` was `samples`, which is also the evaluators' Monte-Carlo setting: the
      // old name still works, with a warning.
      s.designs = Integer(t, "designs", what, kMin, kMax);
      if (const auto old = t.find("samples"); old != t.end()) {
        if (t.contains("designs")) {
          r_.Error(WhereOf(old->first.source()), what + ": 'samples' is the old name of 'designs'; give designs only");
        } else {
          s.samples = Integer(t, "samples", what, kMin, kMax);
          r_.Warning(WhereOf(old->first.source()),
                     what + ": 'samples' is now 'designs' (how many designs the sampler draws, or the starts of a "
                            "multi-start; 'samples' is the evaluators' Monte-Carlo setting): rename it");
        }
      }
      if (const toml::node* n = t.get("scramble")) {
        if (n->is_boolean()) {
          s.scramble = Written<bool>{*n->value<bool>(), WhereOf(n->source())};
        } else {
          r_.Error(WhereOf(n->source()), what + ": scramble must be true or false");
        }
      }
      s.points_file = String(t, "points_file", what, false);
      s.local = String(t, "local", what, false);
      s.starts = String(t, "starts", what, false);
      s.merge_tolerance = Number(t, "merge_tolerance", what, false);
      if (const toml::node* n = t.get("options")) ReadBackendOptions(*n, what, s);
    }
  }

  // `options = { name = value, ... }`: numbers and strings, handed to the back-end, which
  // checks their names and values.
  void ReadBackendOptions(const toml::node& n, const std::string& what, SolverSection& s) {
    const toml::table* opts = n.as_table();
    if (!opts) {
      r_.Error(WhereOf(n.source()), what + ": options must be a table, e.g. options = { tol = 1e-10 }");
      return;
    }
    s.options_table = SpecTable{WhereOf(n.source())};
    for (SpecEntry& e : EntriesOf(*opts)) {
      if (e.value.type == SpecValue::Type::kFloat) {
        if (!r_.Number(e.value, e.key, what + " options")) continue;
      } else if (e.value.type != SpecValue::Type::kInteger && e.value.type != SpecValue::Type::kString) {
        r_.Error(e.value.at, what + ": option '" + e.key + "' must be a number or a string");
        continue;
      }
      s.options.push_back(std::move(e));
    }
  }

  void ReadOptionalTables() {
    if (const toml::table* t = Table(root_, "pareto", false)) {
      ParetoSection& p = spec_.pareto.emplace();
      p.at = WhereOf(t->source());
      CheckKeys(*t, "[pareto]", {"method", "points", "polish_points", "polish_backend", "polish_evaluations"});
      p.method = String(*t, "method", "[pareto]", false);
      p.points = Integer(*t, "points", "[pareto]", 2, StudyLimits::kParetoPoints);
      p.polish_points = Integer(*t, "polish_points", "[pareto]", 0, StudyLimits::kParetoPoints);
      p.polish_backend = String(*t, "polish_backend", "[pareto]", false);
      p.polish_evaluations = Integer(*t, "polish_evaluations", "[pareto]", 1, StudyLimits::kEvaluations);
    }
    if (const toml::table* t = Table(root_, "reference", false)) {
      ReferenceSection& ref = spec_.reference.emplace();
      ref.at = WhereOf(t->source());
      ref.label = String(*t, "label", "[reference]", false);
      ref.values = EntriesOf(*t, {"label"});
    }
    if (const toml::table* t = Table(root_, "comparison", false)) ReadComparison(*t);
    if (const toml::table* t = Table(root_, "verification", false)) {
      VerificationSection& v = spec_.verification.emplace();
      v.at = WhereOf(t->source());
      CheckKeys(*t, "[verification]", {"samples_factor", "seed_offset"});
      v.samples_factor = Integer(*t, "samples_factor", "[verification]", 2, 1000);
      v.seed_offset = Integer(*t, "seed_offset", "[verification]", 1, static_cast<std::int64_t>(kMaxSeedSetting));
    }
    if (const toml::table* t = Table(root_, "run", false)) ReadRun(*t);
  }

  void ReadComparison(const toml::table& t) {
    ComparisonSection& c = spec_.comparison.emplace();
    c.at = WhereOf(t.source());
    CheckKeys(t, "[comparison]", {"maximize", "minimize", "maximise", "minimise"});
    for (const SpecEntry& e : EntriesOf(t)) {
      if (e.key != "maximize" && e.key != "minimize" && e.key != "maximise" && e.key != "minimise") continue;
      if (e.value.type != SpecValue::Type::kArray) {
        r_.Error(e.value.at, "[comparison] " + e.key + " must be an array of metric names");
        continue;
      }
      ComparisonSection::List& list = c.lists.emplace_back();
      list.key = e.key, list.key_at = e.key_at, list.at = e.value.at;
      for (const SpecValue& m : e.value.items) {
        if (m.type != SpecValue::Type::kString) {
          r_.Error(m.at, "[comparison] " + e.key + " entries must be strings like \"manipulability.mu_max\"");
          continue;
        }
        list.metrics.push_back({m.text, m.at});
      }
    }
  }

  // [run] describes a run, not the study: taken as rehabopt wrote it, nothing refused.
  void ReadRun(const toml::table& t) {
    RunSection& run = spec_.run.emplace();
    run.at = WhereOf(t.source());
    for (SpecEntry& e : EntriesOf(t)) {
      const SpecValue& v = e.value;
      auto text = [&] { return Written<std::string>{v.text, v.at}; };
      auto whole = [&] { return Written<std::int64_t>{v.integer, v.at}; };
      const bool is_text = v.type == SpecValue::Type::kString, is_whole = v.type == SpecValue::Type::kInteger;
      if (e.key == "rehabopt_version" && is_text) {
        run.rehabopt_version = text();
      } else if (e.key == "started_utc" && is_text) {
        run.started_utc = text();
      } else if (e.key == "host" && is_text) {
        run.host = text();
      } else if (e.key == "threads" && is_whole) {
        run.threads = whole();
      } else if (e.key == "hardware_threads" && is_whole) {
        run.hardware_threads = whole();
      } else if (e.key == "sweep" && v.type == SpecValue::Type::kTable) {
        run.sweep = v.entries;
      } else if (v.type != SpecValue::Type::kOther) {  // a date or time: dropped
        run.other.push_back(std::move(e));
      }
    }
  }

  Reader& r_;
  const toml::table& root_;
  StudySpec spec_;
};

}  // namespace

std::optional<StudySpec> ReadStudySpec(Reader& r, std::string_view text, const std::string& file_name) {
  toml::table root;
  try {
    root = toml::parse(text, file_name);
  } catch (const toml::parse_error& e) {
    r.Error(WhereOf(e.source()), std::string("malformed TOML: ") + std::string(e.description()));
    return std::nullopt;
  }
  return SpecReader(r, root).Read();
}

}  // namespace rehabopt::study_loading
