#include "engine/study_builder.hpp"

#include <algorithm>

namespace rehabopt::study_loading {

std::optional<Metric> StudyBuilder::Output(int evaluator, const toml::table& t, const std::string& what) {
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

std::string StudyBuilder::Prefix(int evaluator) const {
  const std::string& name = s_.evaluators[evaluator].evaluator->name();
  int k = 0;
  for (int i = 0; i <= evaluator; ++i) k += s_.evaluators[i].evaluator->name() == name ? 1 : 0;
  return k == 1 ? name : name + "#" + std::to_string(k);
}

void StudyBuilder::ReadObjective() {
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

std::optional<std::pair<Metric, bool>> StudyBuilder::ReadObjectiveTable(const toml::table& t, const std::string& what,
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

void StudyBuilder::ReadPareto(std::size_t num_objectives) {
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

void StudyBuilder::ReadResiduals() {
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

void StudyBuilder::ReadConstraints() {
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

void StudyBuilder::ReadReference() {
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

std::optional<Metric> StudyBuilder::MetricByLabel(const std::string& label, const toml::source_region& at) {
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
    if (!spec || !spec->Evaluates(s_.problem->kind)) {
      r_.Error(at, "metric '" + label + "': unknown evaluator '" + ev_name + "' for problem " + s_.problem->kind);
      return std::nullopt;
    }
    s_.evaluators.push_back({spec, spec->Defaults(), spec->Make(spec->Defaults(), *s_.problem)});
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

void StudyBuilder::ReadComparison() {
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

void StudyBuilder::ReadVerification() {
  const toml::table* t = r_.Table(root_, "verification", false);
  if (!t) return;
  r_.CheckKeys(*t, "[verification]", {"samples_factor", "seed_offset"});
  Verification v;
  if (auto f = r_.Integer(*t, "samples_factor", "[verification]", 2, 1000)) v.samples_factor = static_cast<int>(*f);
  if (auto o = r_.Integer(*t, "seed_offset", "[verification]", 1, static_cast<std::int64_t>(kMaxSeedSetting))) {
    v.seed_offset = *o;
  }
  toml::table& resolved = Resolved("verification");
  resolved.insert_or_assign("samples_factor", static_cast<std::int64_t>(v.samples_factor));
  resolved.insert_or_assign("seed_offset", v.seed_offset);
  auto at = [&](const char* key) { return t->get(key) ? t->get(key)->source() : t->source(); };
  bool any = false;
  for (std::size_t i = 0; i < s_.evaluators.size(); ++i) {
    const EvaluatorUse& use = s_.evaluators[i];
    if (!use.spec->monte_carlo) continue;
    any = true;
    const double samples = use.settings.at("samples")[0] * v.samples_factor;
    const double seed = use.settings.at("seed")[0] + static_cast<double>(v.seed_offset);
    if (samples > kMaxCountSetting) {
      r_.Error(at("samples_factor"), "[verification] samples_factor = " + std::to_string(v.samples_factor) + " asks " +
                                Prefix(static_cast<int>(i)) + " for " + Num(samples) + " samples, above the " +
                                Num(kMaxCountSetting) + " a Monte-Carlo evaluator may draw");
    }
    if (seed > kMaxSeedSetting) {
      r_.Error(at("seed_offset"), "[verification] seed_offset = " + std::to_string(v.seed_offset) + " moves the seed of " +
                                Prefix(static_cast<int>(i)) + " past " + Num(kMaxSeedSetting));
    }
  }
  // The file's own evaluator names decide, so that a setting error in an evaluator's table
  // (which leaves it unbuilt) is not reported a second time as "no Monte-Carlo evaluator".
  // (Read without the Reader: a table of the wrong type has been reported where it is read.)
  auto monte_carlo = [](const toml::table* e) {
    const toml::node* name = e ? e->get("evaluator") : nullptr;
    const EvaluatorSpec* spec = name && name->is_string() ? FindEvaluator(*name->value<std::string>()) : nullptr;
    return spec && spec->monte_carlo;
  };
  for (const char* key : {"objective", "constraint", "residual"}) {
    const toml::node* n = root_.get(key);
    if (n && n->is_table()) any = any || monte_carlo(n->as_table());
    if (n && n->is_array()) {
      for (const toml::node& e : *n->as_array()) any = any || monte_carlo(e.as_table());
    }
  }
  if (!any) {
    r_.Error(t->source(), "[verification] re-evaluates with more Monte-Carlo samples, and no evaluator of this study "
                          "is a Monte-Carlo one");
  }
  s_.verification = v;
}

void StudyBuilder::CollectMetrics() {
  for (std::size_t i = 0; i < s_.evaluators.size(); ++i) {
    const Evaluator& e = *s_.evaluators[i].evaluator;
    const std::string prefix = Prefix(static_cast<int>(i));
    for (int k = 0; k < e.num_outputs(); ++k) {
      const Unit u = DisplayUnit(e.outputs()[k].quantity);
      s_.metrics.push_back({static_cast<int>(i), k, prefix + "." + WithUnit(e.outputs()[k].name, u), u});
    }
  }
}

}  // namespace rehabopt::study_loading
