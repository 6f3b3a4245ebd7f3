#pragma once
// [sweep]: one study per combination of swept values. A key is a [problem] parameter, a
// setting of an evaluator or analysis the study uses (one number, or an array for a
// setting of several: load_N = [[100.0, 100.0], [150.0, 150.0]]), or under [sweep.solver]
// a number of every [solver] table (solver.xtol_rel, solver.designs). Internal to engine/study*.
#include <optional>
#include <string>
#include <vector>

#include "engine/study_builder.hpp"

namespace rehabopt::study_loading {

struct SweepAxis {
  enum class Target { kParameter, kSetting, kSolver };
  std::string key;  // as written: "b_mm", "load_N", "solver.xtol_rel"
  Target target = Target::kParameter;
  std::vector<std::vector<double>> values;  // as written, each one number or a setting's array
  // A valid value to check the rest of the study with when the sweep has errors.
  std::optional<std::vector<double>> probe;
  bool whole = false;  // written as an integer (the solver's counts)
};

// The axes of the file's [sweep], every problem of it reported at its line.
std::vector<SweepAxis> ReadSweep(Reader& r, const StudySpec& spec);

// Puts `value` of `axis` into the tables of `spec` it sweeps.
void PutSweptValue(StudySpec& spec, const SweepAxis& axis, const std::vector<double>& value);

// "100", "100_150", "800.0001", "1e-07": a value as the studies' names write it, whole
// numbers in full and the rest in the shortest text that reads back as the value.
std::string SweepName(const std::vector<double>& value);

}  // namespace rehabopt::study_loading
