#include "engine/study_sweep.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>

namespace rehabopt::study_loading {
namespace {

// A problem parameter, in its unit and physical range.
void CheckParameterAxis(Reader& r, const toml::source_region& at, const ProblemSpec& spec, int idx, SweepAxis& axis) {
  const UnitName un = SplitUnitName(axis.key);
  const ParameterSpec& p = spec.parameters[idx];
  if (un.unit.quantity != p.quantity) {
    r.Error(at, "[sweep]: '" + axis.key + "': parameter '" + p.name + "' is " + std::string(QuantityName(p.quantity)) +
                    "; write it as " + AcceptedSpellings(p.name, p.quantity));
    return;
  }
  for (const auto& value : axis.values) {
    if (value.size() != 1) {
      r.Error(at, "[sweep]: '" + axis.key + "' is a parameter: each value is one number");
      return;
    }
    const double si = value[0] * un.unit.to_si;
    if (si < p.lower - 1e-12 || si > p.upper + 1e-12) {
      r.Error(at, "[sweep]: '" + axis.key + "' = " + Num(value[0]) + " is outside the range of " + p.name + ", [" +
                      Num(p.lower / un.unit.to_si) + ", " + Num(p.upper / un.unit.to_si) + "]");
    } else if (!axis.probe) {
      axis.probe = value;
    }
  }
  if (!axis.probe) axis.probe = std::vector<double>{p.lower / un.unit.to_si};
}

// A setting of the evaluators or analyses that declare it, within its declared range.
void CheckSettingAxis(Reader& r, const toml::table& root, const toml::source_region& at, const SettingSpec& setting,
                      SweepAxis& axis) {
  for (const toml::table* t : SettingTables(root, axis.key, nullptr)) {
    if (t->contains(axis.key)) {
      r.Error(t->get(axis.key)->source(), "[sweep]: '" + axis.key + "' is also set here; a swept setting takes its "
                                                                    "values from [sweep] only");
    }
  }
  const Unit unit = SplitUnitName(axis.key).unit;
  for (const auto& value : axis.values) {
    std::vector<double> si = value;
    for (double& v : si) v *= unit.to_si;
    if (const std::string why = SettingProblem(setting, si, unit); !why.empty()) {
      std::string shown;
      for (double v : value) {
        if (!shown.empty()) shown += ", ";
        shown += Num(v);
      }
      r.Error(at, "[sweep]: '" + axis.key + "' = " + (value.size() == 1 ? shown : "[" + shown + "]") + ": " + why);
    } else if (!axis.probe) {
      axis.probe = value;
    }
  }
  axis.target = SweepAxis::Target::kSetting;
}

// A number of every [solver] table.
void CheckSolverAxis(Reader& r, const toml::table& root, const toml::source_region& at, SweepAxis& axis) {
  if (axis.key == "solver.samples") {  // the old name of designs, as in [solver]
    r.Warning(at, "[sweep.solver]: 'samples' is now 'designs' (the evaluators' Monte-Carlo setting is 'samples'): "
                  "rename it");
    axis.key = "solver.designs";
  }
  const std::string name = axis.key.substr(std::strlen("solver."));
  const auto* key = std::find_if(std::begin(kSolverNumberKeys), std::end(kSolverNumberKeys),
                                 [&](const SolverNumberKey& k) { return name == k.name; });
  if (key == std::end(kSolverNumberKeys)) {
    std::vector<std::string> valid;
    for (const SolverNumberKey& k : kSolverNumberKeys) valid.push_back(k.name);
    r.Error(at, "[sweep.solver]: '" + name + "' is not a number of [solver]; valid: " + Join(valid));
    return;
  }
  for (const toml::table* t : SolverTables(root)) {
    for (const std::string& set : {name, std::string(name == "designs" ? "samples" : "")}) {
      if (!set.empty() && t->contains(set)) {
        r.Error(t->get(set)->source(), "[sweep]: '" + axis.key + "' is also set here; a swept solver setting takes its "
                                                                 "values from [sweep] only");
      }
    }
  }
  for (const auto& value : axis.values) {
    if (value.size() != 1 || (key->whole && (value[0] != std::floor(value[0]) || std::abs(value[0]) > 1e15))) {
      r.Error(at, "[sweep]: '" + axis.key + "': each value is one " + (key->whole ? "whole number" : "number"));
      return;
    }
  }
  axis.target = SweepAxis::Target::kSolver;
  axis.whole = key->whole;
  if (!axis.values.empty()) axis.probe = axis.values.front();  // its range is checked as the solver reads it
}

// The kind [problem] names, or null.
const ProblemKind* KindOf(const toml::table& root) {
  const toml::table* problem = root.get_as<toml::table>("problem");
  const toml::node* kind = problem ? problem->get("kind") : nullptr;
  return kind && kind->is_string() ? FindProblem(*kind->value<std::string>()) : nullptr;
}

// What `axis.key` names, checked here, at the [sweep] line, rather than once per study.
void CheckSweptKey(Reader& r, const toml::table& root, const toml::source_region& at, SweepAxis& axis) {
  if (axis.key.rfind("solver.", 0) == 0) return CheckSolverAxis(r, root, at, axis);
  const ProblemKind* problem_kind = KindOf(root);
  if (!problem_kind) return;  // the study's own checks say what is wrong with [problem]
  const toml::table* problem = root.get_as<toml::table>("problem");
  Shape shape;
  for (const ShapeKey& k : problem_kind->shape_keys) {
    const toml::node* n = problem->get(k.name);
    if (!n || !n->is_integer()) return;  // said at [problem]
    shape.emplace(k.name, static_cast<int>(std::clamp<std::int64_t>(*n->value<std::int64_t>(), INT32_MIN, INT32_MAX)));
  }
  std::shared_ptr<const ProblemSpec> spec;
  try {
    spec = problem_kind->MakeProblem(shape);
  } catch (const std::invalid_argument&) {
    return;  // said at [problem]
  }
  if (const int idx = spec->IndexOf(SplitUnitName(axis.key).base); idx >= 0) {
    return CheckParameterAxis(r, at, *spec, idx, axis);
  }
  const SettingSpec* setting = nullptr;
  if (SettingTables(root, axis.key, &setting).empty()) {
    std::vector<std::string> valid;
    for (const auto& p : spec->parameters) valid.push_back(AcceptedSpellings(p.name, p.quantity));
    r.Error(at, "[sweep]: '" + axis.key + "' is neither a parameter of " + spec->kind +
                    " nor a setting of an evaluator or analysis this study uses (solver settings go in "
                    "[sweep.solver]); parameters: " + Join(valid));
    return;
  }
  CheckSettingAxis(r, root, at, *setting, axis);
}

// The values of one swept key: a list (of numbers, or of arrays for a setting of several
// numbers) or a range {from, to, step} of numbers.
SweepAxis ReadAxis(Reader& r, const toml::table& root, const std::string& key, const toml::source_region& key_at,
                   const toml::node& node) {
  const std::string what = "[sweep] " + key;
  SweepAxis axis;
  axis.key = key;
  if (const ProblemKind* kind = KindOf(root)) {
    for (const ShapeKey& k : kind->shape_keys) {
      if (k.name == key) {
        r.Error(key_at, what + ": '" + key + "' shapes the problem's parameter list and cannot be swept; write one "
                                             "study per value");
        return axis;
      }
    }
  }
  const toml::table* problem = root.get_as<toml::table>("problem");
  if (problem && problem->contains(key)) {
    r.Error(key_at, what + ": '" + key + "' is also set in [problem]; a swept parameter takes its values from [sweep] only");
  }
  if (const toml::array* list = node.as_array()) {
    for (const toml::node& v : *list) {
      if (v.is_array()) {
        if (auto x = r.Numbers(v, key, "[sweep]", 0)) axis.values.push_back(*x);
      } else if (auto x = r.NumberNode(v, key, "[sweep]")) {
        axis.values.push_back({*x});
      }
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
          axis.values.push_back({*from + static_cast<double>(i) * *step});
        }
      }
    }
  } else {
    r.Error(node.source(), what + " must be a list of values [v1, v2, ...] or a range {from = ..., to = ..., step = ...}");
  }
  CheckSweptKey(r, root, key_at, axis);
  return axis;
}

}  // namespace

std::vector<SweepAxis> ReadSweep(Reader& r, const toml::table& root) {
  std::vector<SweepAxis> axes;
  const toml::table* sweep = r.Table(root, "sweep", false);
  if (!sweep) return axes;
  // In the order of the file: the last key varies fastest.
  for (const auto& [key, node] : InFileOrder(*sweep)) {
    const std::string k(key->str());
    if (k == "solver" && node->is_table() && !node->as_table()->contains("from")) {
      for (const auto& [solver_key, values] : InFileOrder(*node->as_table())) {
        axes.push_back(ReadAxis(r, root, "solver." + std::string(solver_key->str()), solver_key->source(), *values));
      }
    } else {
      axes.push_back(ReadAxis(r, root, k, key->source(), *node));
    }
  }
  if (axes.empty()) r.Error(sweep->source(), "[sweep] is empty: name a [problem] parameter or a setting, and its values");
  long long combinations = 1;  // saturated: five keys of 10,000 values must not wrap around
  for (const SweepAxis& a : axes) {
    combinations = std::min<long long>(StudyLimits::kStudies + 1,
                                       combinations * static_cast<long long>(std::max<std::size_t>(1, a.values.size())));
  }
  if (combinations > StudyLimits::kStudies) {
    r.Error(sweep->source(), "[sweep] makes more than " + std::to_string(StudyLimits::kStudies) + " studies");
  }
  return axes;
}

void PutSweptValue(toml::table& root, const SweepAxis& axis, const std::vector<double>& value) {
  auto put = [&](toml::table& t, const std::string& key) {
    if (axis.whole) {
      t.insert_or_assign(key, static_cast<std::int64_t>(value[0]));
    } else if (value.size() == 1) {
      t.insert_or_assign(key, value[0]);
    } else {
      t.insert_or_assign(key, ToArray(value));
    }
  };
  switch (axis.target) {
    case SweepAxis::Target::kParameter:
      if (toml::table* problem = root.get_as<toml::table>("problem")) put(*problem, axis.key);
      break;
    case SweepAxis::Target::kSetting:
      for (toml::table* t : SettingTables(root, axis.key, nullptr)) put(*t, axis.key);
      break;
    case SweepAxis::Target::kSolver:
      for (toml::table* t : SolverTables(root)) put(*t, axis.key.substr(std::strlen("solver.")));
      break;
  }
}

std::string SweepName(const std::vector<double>& value) {
  std::string name;
  for (double v : value) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%g", v);
    if (!name.empty()) name += '_';
    name += buf;
  }
  return name;
}

}  // namespace rehabopt::study_loading
