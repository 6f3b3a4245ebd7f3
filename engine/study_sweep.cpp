#include "engine/study_sweep.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace rehabopt::study_loading {
namespace {

// A problem parameter, in its unit and physical range.
void CheckParameterAxis(Reader& r, const Where& at, const ProblemSpec& spec, int idx, SweepAxis& axis) {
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
void CheckSettingAxis(Reader& r, const StudySpec& spec, const Where& at, const SettingSpec& setting,
                      SweepAxis& axis) {
  for (const std::vector<SpecEntry>* t : SettingTables(spec, axis.key, nullptr)) {
    if (const SpecEntry* e = FindEntry(*t, axis.key)) {
      r.Error(e->value.at, "[sweep]: '" + axis.key + "' is also set here; a swept setting takes its "
                                                                    "values from [sweep] only");
    }
  }
  if (setting.type == SettingType::kChoice) {
    r.Error(at, "[sweep]: '" + axis.key + "' is a choice (" + ChoicesText(setting) + "): a sweep sets numbers only");
    return;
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
void CheckSolverAxis(Reader& r, const StudySpec& spec, const Where& at, SweepAxis& axis) {
  if (axis.key == "solver.samples") {  // the old name of designs, as in [solver]
    r.Warning(at, "[sweep.solver]: 'samples' is now 'designs' (the evaluators' Monte-Carlo setting is 'samples'): "
                  "rename it");
    axis.key = "solver.designs";
  }
  const std::string name = axis.key.substr(std::strlen("solver."));
  const SolverNumberKey* key = FindSolverNumber(name);
  if (!key) {
    std::vector<std::string> valid;
    for (const SolverNumberKey& k : kSolverNumberKeys) valid.push_back(k.name);
    r.Error(at, "[sweep.solver]: '" + name + "' is not a number of [solver]; valid: " + Join(valid));
    return;
  }
  for (const SolverSection& t : spec.solver.items) {
    std::vector<Where> set;  // designs also under its old name
    if (key->real && t.*key->real) set.push_back((t.*key->real)->at);
    if (key->whole && t.*key->whole) set.push_back((t.*key->whole)->at);
    if (name == "designs" && t.samples) set.push_back(t.samples->at);
    for (const Where& w : set) {
      r.Error(w, "[sweep]: '" + axis.key + "' is also set here; a swept solver setting takes its values from [sweep] "
                 "only");
    }
  }
  const bool whole = key->whole != nullptr;
  for (const auto& value : axis.values) {
    if (value.size() != 1 || (whole && (value[0] != std::floor(value[0]) || std::abs(value[0]) > 1e15))) {
      r.Error(at, "[sweep]: '" + axis.key + "': each value is one " + (whole ? "whole number" : "number"));
      return;
    }
  }
  axis.target = SweepAxis::Target::kSolver;
  axis.whole = whole;
  if (!axis.values.empty()) axis.probe = axis.values.front();  // its range is checked as the solver reads it
}

// The kind [problem] names, or null.
const ProblemKind* KindOf(const StudySpec& spec) {
  return spec.problem && spec.problem->kind ? FindProblem(spec.problem->kind->value) : nullptr;
}

// What `axis.key` names, checked here, at the [sweep] line, rather than once per study.
void CheckSweptKey(Reader& r, const StudySpec& spec, const Where& at, SweepAxis& axis) {
  if (axis.key.rfind("solver.", 0) == 0) return CheckSolverAxis(r, spec, at, axis);
  const ProblemKind* problem_kind = KindOf(spec);
  if (!problem_kind) return;  // the study's own checks say what is wrong with [problem]
  Shape shape;
  for (const ShapeKey& k : problem_kind->shape_keys) {
    const SpecEntry* e = FindEntry(spec.problem->values, k.name);
    if (!e || e->value.type != SpecValue::Type::kInteger) return;  // said at [problem]
    shape.emplace(k.name, static_cast<int>(std::clamp<std::int64_t>(e->value.integer, INT32_MIN, INT32_MAX)));
  }
  std::shared_ptr<const ProblemSpec> problem;
  try {
    problem = problem_kind->MakeProblem(shape);
  } catch (const std::invalid_argument&) {
    return;  // said at [problem]
  }
  if (const int idx = problem->IndexOf(SplitUnitName(axis.key).base); idx >= 0) {
    return CheckParameterAxis(r, at, *problem, idx, axis);
  }
  const SettingSpec* setting = nullptr;
  if (SettingTables(spec, axis.key, &setting).empty()) {
    std::vector<std::string> valid;
    for (const auto& p : problem->parameters) valid.push_back(AcceptedSpellings(p.name, p.quantity));
    r.Error(at, "[sweep]: '" + axis.key + "' is neither a parameter of " + problem->kind +
                    " nor a setting of an evaluator or analysis this study uses (solver settings go in "
                    "[sweep.solver]); parameters: " + Join(valid));
    return;
  }
  CheckSettingAxis(r, spec, at, *setting, axis);
}

// The values of one swept key: a list (of numbers, or of arrays for a setting of several
// numbers) or a range {from, to, step} of numbers.
SweepAxis ReadAxis(Reader& r, const StudySpec& spec, const SpecEntry& entry) {
  const std::string& key = entry.key;
  const SpecValue& node = entry.value;
  const std::string what = "[sweep] " + key;
  SweepAxis axis;
  axis.key = key;
  if (const ProblemKind* kind = KindOf(spec)) {
    for (const ShapeKey& k : kind->shape_keys) {
      if (k.name == key) {
        r.Error(entry.key_at, what + ": '" + key + "' shapes the problem's parameter list and cannot be swept; write "
                                                   "one study per value");
        return axis;
      }
    }
  }
  if (spec.problem && FindEntry(spec.problem->values, key)) {
    r.Error(entry.key_at,
            what + ": '" + key + "' is also set in [problem]; a swept parameter takes its values from [sweep] only");
  }
  if (node.type == SpecValue::Type::kArray) {
    for (const SpecValue& v : node.items) {
      if (v.type == SpecValue::Type::kArray) {
        if (auto x = r.Numbers(v, key, "[sweep]", 0)) axis.values.push_back(*x);
      } else if (auto x = r.Number(v, key, "[sweep]")) {
        axis.values.push_back({*x});
      }
    }
    if (node.items.empty()) r.Error(node.at, what + ": the list of values is empty");
  } else if (node.type == SpecValue::Type::kTable) {
    std::optional<double> from, to, step;
    for (const SpecEntry& e : node.entries) {
      std::optional<double>* field = e.key == "from" ? &from : e.key == "to" ? &to : e.key == "step" ? &step : nullptr;
      if (!field) {
        r.Error(e.key_at, "unknown key '" + e.key + "' in " + what + "; valid keys: from, to, step");
      } else if (!(*field = r.Number(e.value, e.key, what))) {
        *field = std::nullopt;
      }
    }
    for (const char* k : {"from", "to", "step"}) {
      if (!FindEntry(node.entries, k)) r.Error(node.at, "missing key '" + std::string(k) + "' in " + what);
    }
    if (from && to && step) {
      if (!(*step > 0) || *to < *from) {
        r.Error(node.at, what + ": needs from <= to and step > 0, got from = " + Num(*from) + ", to = " + Num(*to) +
                             ", step = " + Num(*step));
      } else if ((*to - *from) / *step > 10000) {
        r.Error(node.at, what + ": more than 10000 values; use a larger step");
      } else {
        // The end is included when the steps reach it (to within rounding).
        for (long long i = 0; *from + static_cast<double>(i) * *step <= *to + 1e-9 * *step; ++i) {
          axis.values.push_back({*from + static_cast<double>(i) * *step});
        }
      }
    }
  } else {
    r.Error(node.at, what + " must be a list of values [v1, v2, ...] or a range {from = ..., to = ..., step = ...}");
  }
  // Two studies of one value would be one study twice, under one name.
  for (std::size_t i = 0; i < axis.values.size(); ++i) {
    if (std::find(axis.values.begin(), axis.values.begin() + static_cast<std::ptrdiff_t>(i), axis.values[i]) !=
        axis.values.begin() + static_cast<std::ptrdiff_t>(i)) {
      r.Error(node.at, what + ": the value " + SweepName(axis.values[i]) + " is listed twice");
      break;
    }
  }
  CheckSweptKey(r, spec, entry.key_at, axis);
  return axis;
}

}  // namespace

std::vector<SweepAxis> ReadSweep(Reader& r, const StudySpec& spec) {
  std::vector<SweepAxis> axes;
  if (!spec.sweep) return axes;
  for (const SpecEntry& e : spec.sweep->keys) axes.push_back(ReadAxis(r, spec, e));
  if (axes.empty()) r.Error(spec.sweep->at, "[sweep] is empty: name a [problem] parameter or a setting, and its values");
  long long combinations = 1;  // saturated: five keys of 10,000 values must not wrap around
  for (const SweepAxis& a : axes) {
    combinations = std::min<long long>(StudyLimits::kStudies + 1,
                                       combinations * static_cast<long long>(std::max<std::size_t>(1, a.values.size())));
  }
  if (combinations > StudyLimits::kStudies) {
    r.Error(spec.sweep->at, "[sweep] makes more than " + std::to_string(StudyLimits::kStudies) + " studies");
  }
  return axes;
}

void PutSweptValue(StudySpec& spec, const SweepAxis& axis, const std::vector<double>& value) {
  const SpecValue v = axis.whole ? SpecValue::Integer(static_cast<std::int64_t>(value[0]))
                                 : SpecValue::Numbers(value, value.size() != 1);
  switch (axis.target) {
    case SweepAxis::Target::kParameter:
      if (spec.problem) SetEntry(spec.problem->values, axis.key, v);
      break;
    case SweepAxis::Target::kSetting:
      for (std::vector<SpecEntry>* t : SettingTables(spec, axis.key, nullptr)) SetEntry(*t, axis.key, v);
      break;
    case SweepAxis::Target::kSolver:
      if (const SolverNumberKey* key = FindSolverNumber(axis.key.substr(std::strlen("solver.")))) {
        for (SolverSection& t : spec.solver.items) SetSolverNumber(t, *key, value[0]);
      }
      break;
  }
}

std::string SweepName(const std::vector<double>& value) {
  std::string name;
  for (double v : value) {
    if (!name.empty()) name += '_';
    char buf[40];
    if (v == std::floor(v) && std::abs(v) < 1e15) {  // whole numbers in full: 1000000, not 1e+06
      std::snprintf(buf, sizeof buf, "%.0f", v);
      name += buf;
      continue;
    }
    // The fewest significant digits that read back as v: distinct values, distinct names.
    for (int digits = 6; digits <= 17; ++digits) {
      std::snprintf(buf, sizeof buf, "%.*g", digits, v);
      if (std::strtod(buf, nullptr) == v) break;
    }
    for (const char* c = buf; *c; ++c) {
      if (*c != '+') name += *c;  // 1e+20 as 1e20: a name's characters only
    }
  }
  return name;
}

}  // namespace rehabopt::study_loading
