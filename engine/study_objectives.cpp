#include "engine/study_builder.hpp"

#include <algorithm>

#include "solvers/registry.hpp"

namespace rehabopt::study_loading {

std::optional<Metric> StudyBuilder::Output(int evaluator, const EvaluatorSection& t) {
  if (!t.output) return std::nullopt;
  const std::string* written = &t.output->value;
  const Evaluator& e = *s_.evaluators[evaluator].evaluator;
  const UnitName un = SplitUnitName(*written);
  const int idx = e.OutputIndex(un.base);
  std::vector<std::string> valid;
  for (const auto& o : e.outputs()) valid.push_back(AcceptedSpellings(o.name, o.quantity));
  if (idx < 0 || e.outputs()[idx].quantity != un.unit.quantity) {
    r_.Error(t.output->at, "evaluator " + e.name() + " has no output '" + *written +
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
  if (!spec_.residual.empty()) {
    if (!spec_.objective.empty()) {
      r_.Error(spec_.objective.at, "give either [objective] or [[residual]] tables (least squares), not both");
    }
    ReadResiduals();
    return;
  }
  const auto& tables = spec_.objective.items;
  if (tables.empty()) {
    r_.Error(spec_.at, "missing table [objective] (or [[residual]] tables)");
    return;
  }
  for (std::size_t k = 0; k < tables.size(); ++k) {
    const std::string what = tables.size() == 1 ? "[objective]" : "[[objective]] #" + std::to_string(k + 1);
    if (auto o = ReadObjectiveTable(tables[k], what, &Resolved().objective.items[k].settings)) s_.objectives.push_back(*o);
  }
  if (!s_.objectives.empty()) s_.objective = s_.objectives[0].first, s_.maximize = s_.objectives[0].second;
  if (s_.objectives.size() == 1) s_.objectives.clear();  // single objective
  ReadPareto(tables.size());
}

std::optional<std::pair<Metric, bool>> StudyBuilder::ReadObjectiveTable(const ObjectiveSection& t, const std::string& what,
                                                                        std::vector<SpecEntry>* resolved) {
  auto ev = Use(t, what, {"evaluator", "output", "sense"}, resolved);
  // Both spellings, as users write them.
  const std::string sense = t.sense ? t.sense->value : "";
  const bool maximize = sense == "maximize" || sense == "maximise";
  if (t.sense && !maximize && sense != "minimize" && sense != "minimise") {
    r_.Error(t.sense->at, what + " sense must be \"minimize\" or \"maximize\" (or \"minimise\", \"maximise\"), got \"" +
                              sense + "\"");
    return std::nullopt;
  }
  if (!ev || !t.sense) return std::nullopt;
  auto m = Output(*ev, t);
  if (!m) return std::nullopt;
  return std::make_pair(*m, maximize);
}

void StudyBuilder::ReadPareto(std::size_t num_objectives) {
  if (!spec_.pareto) {
    if (num_objectives >= 2) {
      ParetoSection& p = Resolved().pareto.emplace();
      p.method = Written<std::string>{"weighted_sum", {}};
      p.points = Written<std::int64_t>{s_.pareto.points, {}};
      p.polish_points = Written<std::int64_t>{s_.pareto.polish_points, {}};
      p.polish_backend = Written<std::string>{s_.pareto.polish_backend, {}};
      p.polish_evaluations = Written<std::int64_t>{s_.pareto.polish_evaluations, {}};
    }
    return;
  }
  const ParetoSection& t = *spec_.pareto;
  if (num_objectives < 2) {
    r_.Error(t.at, "[pareto] needs two or more [[objective]] tables");
    return;
  }
  const std::string method = t.method ? t.method->value : "weighted_sum";
  if (method == "epsilon_constraint") {
    s_.pareto.method = ParetoSettings::Method::kEpsilonConstraint;
  } else if (method != "weighted_sum") {
    r_.Error(t.method->at, "[pareto] method must be \"weighted_sum\" or \"epsilon_constraint\", got \"" + method + "\"");
  }
  if (t.points) s_.pareto.points = static_cast<int>(t.points->value);
  // Sub-problems: weighted sums C(points + k - 2, k - 1), epsilon levels points^(k - 1).
  const auto k = static_cast<long long>(num_objectives);
  long long subproblems = 1;
  for (long long j = 1; j < k && subproblems <= StudyLimits::kParetoSubproblems; ++j) {
    subproblems = s_.pareto.method == ParetoSettings::Method::kWeightedSum
                      ? subproblems * (s_.pareto.points - 1 + j) / j
                      : subproblems * s_.pareto.points;
  }
  if (subproblems > StudyLimits::kParetoSubproblems) {
    r_.Error(t.points ? t.points->at : t.at,
             "[pareto]: " + std::to_string(num_objectives) + " objectives with points = " +
                 std::to_string(s_.pareto.points) + " make more than " +
                 std::to_string(StudyLimits::kParetoSubproblems) + " sub-problems; use fewer points");
  }
  // Polishing: by default as many front members as the sweep has points per axis.
  s_.pareto.polish_points = t.polish_points ? static_cast<int>(t.polish_points->value) : s_.pareto.points;
  if (t.polish_evaluations) s_.pareto.polish_evaluations = static_cast<int>(t.polish_evaluations->value);
  if (t.polish_backend) s_.pareto.polish_backend = t.polish_backend->value;
  if (static_cast<long long>(s_.pareto.polish_points) * s_.pareto.polish_evaluations > StudyLimits::kEvaluations) {
    r_.Error(t.polish_evaluations ? t.polish_evaluations->at : t.at,
             "[pareto]: polish_points x polish_evaluations = " +
                 std::to_string(static_cast<long long>(s_.pareto.polish_points) * s_.pareto.polish_evaluations) +
                 " evaluations, more than a run's limit of " + std::to_string(StudyLimits::kEvaluations));
  }
  // A local optimiser that keeps the other objectives at least as good: inequality constraints.
  const Where polish_at = t.polish_backend ? t.polish_backend->at : t.at;
  try {
    const SolverCapabilities caps = BackendCapabilities(s_.pareto.polish_backend);
    if (IsSamplingBackend(s_.pareto.polish_backend) || s_.pareto.polish_backend == kMultiStart || caps.needs_budget ||
        caps.multi_objective || !caps.inequality_constraints) {
      r_.Error(polish_at, "[pareto] polish_backend must be a local optimiser that handles inequality constraints, such "
                          "as \"nlopt:LN_COBYLA\" or \"ipopt\", got \"" + s_.pareto.polish_backend + "\"");
    }
  } catch (const BackendUnavailableError& e) {
    r_.Error(polish_at, std::string("[pareto] polish_backend: ") + e.what(), /*unavailable=*/true);
  } catch (const std::exception& e) {
    r_.Error(polish_at, std::string("[pareto] polish_backend: ") + e.what());
  }
  ParetoSection& resolved = *Resolved().pareto;
  resolved.method = Written<std::string>{method, t.method ? t.method->at : Where{}};
  resolved.points = Written<std::int64_t>{s_.pareto.points, t.points ? t.points->at : Where{}};
  resolved.polish_points = Written<std::int64_t>{s_.pareto.polish_points, t.polish_points ? t.polish_points->at : Where{}};
  resolved.polish_backend = Written<std::string>{s_.pareto.polish_backend, t.polish_backend ? t.polish_backend->at : Where{}};
  resolved.polish_evaluations =
      Written<std::int64_t>{s_.pareto.polish_evaluations, t.polish_evaluations ? t.polish_evaluations->at : Where{}};
}

void StudyBuilder::ReadResiduals() {
  s_.objective = Metric{-1, -1, "sum_of_squares", DisplayUnit(Quantity::kDimensionless)};
  s_.maximize = false;
  for (std::size_t k = 0; k < spec_.residual.items.size(); ++k) {
    const ResidualSection& t = spec_.residual.items[k];
    const std::string what = "[[residual]] #" + std::to_string(k + 1);
    ResidualSection& rt = Resolved().residual.items[k];
    auto ev = Use(t, what, {"evaluator", "output", "target", "scale"}, &rt.settings);
    if (t.scale && !(t.scale->value > 0)) {
      r_.Error(t.scale->at, what + ": scale must be > 0, got " + Num(t.scale->value));
      continue;
    }
    if (!ev || !t.target) continue;
    auto m = Output(*ev, t);
    if (!m) continue;
    if (!t.scale) rt.scale = Written<double>{1.0, {}};
    s_.residuals.push_back({*m, t.target->value * m->unit.to_si, (t.scale ? t.scale->value : 1.0) * m->unit.to_si});
  }
}

void StudyBuilder::ReadConstraints() {
  for (std::size_t k = 0; k < spec_.constraint.items.size(); ++k) {
    const ConstraintSection& t = spec_.constraint.items[k];
    const std::string what = "[[constraint]] #" + std::to_string(k + 1);
    auto ev = Use(t, what, {"evaluator", "output", "lower", "upper"}, &Resolved().constraint.items[k].settings);
    const auto& lo = t.lower;
    const auto& hi = t.upper;
    if (!lo && !hi) r_.Error(t.at, what + " needs 'lower', 'upper' or both");
    if (lo && hi && lo->value > hi->value) {
      r_.Error(lo->at, what + ": lower = " + Num(lo->value) + " > upper = " + Num(hi->value));
      continue;
    }
    if (!ev) continue;
    auto m = Output(*ev, t);
    if (!m || (!lo && !hi)) continue;
    s_.constraints.push_back({*m, lo ? lo->value * m->unit.to_si : -kInf, hi ? hi->value * m->unit.to_si : kInf});
  }
}

void StudyBuilder::ReadReference() {
  if (!spec_.reference) return;
  const ReferenceSection& t = *spec_.reference;
  ReferencePoint ref;
  ref.label = t.label ? t.label->value : "reference";
  std::vector<std::string> allowed{"label"};
  for (const auto& d : s_.design) allowed.push_back(d.name);
  for (const SpecEntry& e : t.values) {
    if (std::find(allowed.begin(), allowed.end(), e.key) == allowed.end()) {
      r_.Error(e.key_at, "unknown key '" + e.key + "' in [reference]; valid keys: " + Join(allowed));
    }
  }
  for (const auto& d : s_.design) {
    const SpecEntry* e = FindEntry(t.values, d.name);
    if (!e) {
      r_.Error(t.at, "missing key '" + d.name + "' in [reference]");
      return;
    }
    auto v = r_.Number(e->value, d.name, "[reference]");
    if (!v) return;
    if (!InPhysicalRange(d.parameter, *v * d.unit.to_si, e->value.at, d.name, d.unit)) return;
    ref.x.push_back(*v * d.unit.to_si);
  }
  s_.reference = ref;
}

std::optional<Metric> StudyBuilder::MetricByLabel(const std::string& label, const Where& at) {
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
    // A metric's own evaluator: its defaults, and the study's [requirements] it declares.
    std::vector<SpecEntry> given;
    if (spec_.requirements) {
      for (const SpecEntry& q : spec_.requirements->values) {
        const UnitName un = SplitUnitName(q.key);
        for (const SettingSpec& ss : spec->settings) {
          if (ss.requirement && ss.name == un.base && ss.quantity == un.unit.quantity) given.push_back(q);
        }
      }
    }
    std::map<std::string, Where> where;
    const auto settings = ReadSettings(given, "[comparison] metric " + label, {}, spec->settings,
                                       "evaluator " + spec->name, nullptr, where);
    if (!settings) return std::nullopt;
    try {
      s_.evaluators.push_back({spec, *settings, spec->Make(*settings, *s_.problem)});
    } catch (const SettingError& e) {
      auto w = where.find(e.setting());
      r_.Error(w != where.end() ? w->second : at, "[comparison] metric " + label + ": " + e.what());
      return std::nullopt;
    }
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
  if (!spec_.comparison) {
    // A multi-objective study compares the reference in its own objectives.
    if (s_.reference) s_.dominance = s_.objectives;
    return;
  }
  if (!s_.reference) {
    r_.Error(spec_.comparison->at, "[comparison] compares designs with the [reference] design: add [reference]");
  }
  for (const ComparisonSection::List& list : spec_.comparison->lists) {
    for (const Written<std::string>& label : list.metrics) {
      if (auto m = MetricByLabel(label.value, label.at)) s_.dominance.emplace_back(*m, list.key.rfind("maxim", 0) == 0);
    }
  }
}

void StudyBuilder::ReadVerification() {
  if (!spec_.verification) return;
  const VerificationSection& t = *spec_.verification;
  Verification v;
  if (t.samples_factor) v.samples_factor = static_cast<int>(t.samples_factor->value);
  if (t.seed_offset) v.seed_offset = t.seed_offset->value;
  VerificationSection& resolved = *Resolved().verification;
  resolved.samples_factor = Written<std::int64_t>{v.samples_factor, t.samples_factor ? t.samples_factor->at : Where{}};
  resolved.seed_offset = Written<std::int64_t>{v.seed_offset, t.seed_offset ? t.seed_offset->at : Where{}};
  const Where samples_at = t.samples_factor ? t.samples_factor->at : t.at;
  const Where seed_at = t.seed_offset ? t.seed_offset->at : t.at;
  bool any = false;
  for (std::size_t i = 0; i < s_.evaluators.size(); ++i) {
    const EvaluatorUse& use = s_.evaluators[i];
    if (!use.spec->monte_carlo) continue;
    any = true;
    const double samples = use.settings.at("samples")[0] * v.samples_factor;
    const double seed = use.settings.at("seed")[0] + static_cast<double>(v.seed_offset);
    if (samples > kMaxCountSetting) {
      r_.Error(samples_at, "[verification] samples_factor = " + std::to_string(v.samples_factor) + " asks " +
                               Prefix(static_cast<int>(i)) + " for " + Num(samples) + " samples, above the " +
                               Num(kMaxCountSetting) + " a Monte-Carlo evaluator may draw");
    }
    if (seed > kMaxSeedSetting) {
      r_.Error(seed_at, "[verification] seed_offset = " + std::to_string(v.seed_offset) + " moves the seed of " +
                            Prefix(static_cast<int>(i)) + " past " + Num(kMaxSeedSetting));
    }
  }
  // The file's own evaluator names decide, so that a setting error in an evaluator's table
  // (which leaves it unbuilt) is not reported a second time as "no Monte-Carlo evaluator".
  auto monte_carlo = [&](const auto& tables) {
    for (const auto& e : tables.items) {
      const EvaluatorSpec* spec = e.evaluator ? FindEvaluator(e.evaluator->value) : nullptr;
      if (spec && spec->monte_carlo) return true;
    }
    return false;
  };
  any = any || monte_carlo(spec_.objective) || monte_carlo(spec_.constraint) || monte_carlo(spec_.residual);
  if (!any) {
    r_.Error(t.at, "[verification] re-evaluates with more Monte-Carlo samples, and no evaluator of this study is a "
                   "Monte-Carlo one");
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
