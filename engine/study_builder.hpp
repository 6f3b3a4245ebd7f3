#pragma once
// Builds a Study from a study's specification, every problem going to the Reader; split by
// part of the file: study_builder.cpp (study, problem, design, parameters, evaluator and
// analysis settings), study_objectives.cpp (objectives, constraints, reference, metrics),
// study_solvers.cpp (solver runs and their back-ends). Internal to engine/study*.
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "engine/study.hpp"
#include "engine/study_reader.hpp"

namespace rehabopt::study_loading {

// The settings of the tables of a study whose evaluator or analysis declares the setting
// `key` (its name with a unit of its quantity): where a swept setting goes. `spec` gets the
// declaration; `each`, if given, each table's.
template <typename Spec>
auto SettingTables(Spec& study, const std::string& key, const SettingSpec** spec,
                   std::vector<const SettingSpec*>* each = nullptr) {
  using Entries = std::conditional_t<std::is_const_v<Spec>, const std::vector<SpecEntry>, std::vector<SpecEntry>>;
  std::vector<Entries*> tables;
  const UnitName un = SplitUnitName(key);
  auto consider = [&](Entries& settings, const std::vector<SettingSpec>& declared) {
    for (const SettingSpec& ss : declared) {
      if (ss.name == un.base && ss.quantity == un.unit.quantity) {
        tables.push_back(&settings);
        if (spec) *spec = &ss;
        if (each) each->push_back(&ss);
      }
    }
  };
  auto evaluators = [&](auto& list) {
    for (auto& t : list.items) {
      if (!t.evaluator) continue;
      if (const EvaluatorSpec* e = FindEvaluator(t.evaluator->value)) consider(t.settings, e->settings);
    }
  };
  evaluators(study.objective);
  evaluators(study.constraint);
  evaluators(study.residual);
  for (auto& a : study.analysis.items) {
    if (!a.kind) continue;
    if (const AnalysisSpec* spec_of = FindAnalysis(a.kind->value)) consider(a.settings, spec_of->settings);
  }
  return tables;
}

// The numbers of a [solver] table that [sweep.solver] may vary: a real or a whole one.
struct SolverNumberKey {
  const char* name;
  std::optional<Written<double>> SolverSection::*real;
  std::optional<Written<std::int64_t>> SolverSection::*whole;
};
inline const SolverNumberKey kSolverNumberKeys[] = {
    {"xtol_rel", &SolverSection::xtol_rel, nullptr},
    {"ftol_rel", &SolverSection::ftol_rel, nullptr},
    {"ftol_abs", &SolverSection::ftol_abs, nullptr},
    {"max_evaluations", nullptr, &SolverSection::max_evaluations},
    {"max_time_s", &SolverSection::max_time_s, nullptr},
    {"constraint_tolerance", &SolverSection::constraint_tolerance, nullptr},
    {"failure_penalty", &SolverSection::failure_penalty, nullptr},
    {"evaluation_retries", nullptr, &SolverSection::evaluation_retries},
    {"grid_points", nullptr, &SolverSection::grid_points},
    {"designs", nullptr, &SolverSection::designs},
    {"merge_tolerance", &SolverSection::merge_tolerance, nullptr}};

// The key of [sweep.solver] `name`, or null.
const SolverNumberKey* FindSolverNumber(const std::string& name);
// The number a solver table writes for `key` (nullopt: it does not).
std::optional<double> SolverNumber(const SolverSection& s, const SolverNumberKey& key);
void SetSolverNumber(SolverSection& s, const SolverNumberKey& key, double value);

// The study of a file's specification (any swept values put in).
Study Build(Reader& reader, const StudySpec& spec, const std::string& file_name);

class StudyBuilder {
 public:
  StudyBuilder(Reader& r, const StudySpec& spec, Study& s) : r_(r), spec_(spec), s_(s) {}

  void Build();

 private:
  // [[analysis]]: kind and the analysis's settings.
  void ReadAnalyses();

  // The problem's own check of the robot, at the fixed values and the design's start (kept
  // in start_ when it passes).
  void CheckRobot();
  // Each evaluator's and analysis's CheckDesign at start_, a refusal said at the setting's line.
  void CheckSettingsAtStart();
  // Where [problem] writes `key`; [problem] itself for a parameter left to its default.
  Where KeySource(const std::string& key) const;

  void ReadStudyTable();

  // A resolved study of a [sweep] says in [run] sweep which values it was run at; each must
  // be what the study sets (in [problem], or in the tables of a swept setting), so that a
  // hand-written [run] cannot make a summary claim a sweep that did not happen.
  void ReadSweptValues();

  bool ReadProblem();

  // Resolves a name with unit to a problem parameter; reports what is wrong.
  int Parameter(const std::string& written, const Where& at, Unit* unit);

  bool InPhysicalRange(int idx, double si, const Where& at, const std::string& written, const Unit& unit);

  void ReadDesign();

  std::optional<DesignVariable> ReadDesignEntry(const DesignSection& t, const std::string& what);

  // [problem]: each parameter a number, or an expression of others (a derived parameter).
  void ReadFixedParameters();
  // The derived parameters' names resolved and checked, ordered so that each comes after
  // those it uses: Study::derived.
  void ReadDerived(std::vector<DerivedParameter> derived);

  // A kTable setting's file: `key = "file.csv"` relative to the study file's folder, its
  // rows checked against the setting's columns (errors name file:line and the column).
  std::optional<std::vector<double>> ReadTableSetting(const SettingSpec& spec, const SpecEntry& entry,
                                                      const std::string& what, std::vector<SpecEntry>* resolved);
  // The settings of a table, in SI, defaults filled in and written into `resolved` in their
  // display units; `where` gets each given setting's place.
  std::optional<Settings> ReadSettings(const std::vector<SpecEntry>& given, const std::string& what,
                                       const std::vector<std::string>& own_keys, const std::vector<SettingSpec>& specs,
                                       const std::string& owner, std::vector<SpecEntry>* resolved,
                                       std::map<std::string, Where>& where);

  // The evaluator a table names, with its settings; shared with earlier uses of the same
  // evaluator and settings.
  std::optional<int> Use(const EvaluatorSection& t, const std::string& what, const std::vector<std::string>& own_keys,
                         std::vector<SpecEntry>* resolved);

  std::optional<Metric> Output(int evaluator, const EvaluatorSection& t);

  // The evaluator's name in labels: "manipulability", or "manipulability#2" for its second
  // use with other settings.
  std::string Prefix(int evaluator) const;

  void ReadObjective();

  std::optional<std::pair<Metric, bool>> ReadObjectiveTable(const ObjectiveSection& t, const std::string& what,
                                                            std::vector<SpecEntry>* resolved);

  void ReadPareto(std::size_t num_objectives);

  // [[residual]]: evaluator, output, target and scale in the output's unit, settings.
  void ReadResiduals();

  void ReadConstraints();

  void ReadSolvers();

  // `points_file`: `file` as written, `path` relative to the study file's folder. A regular
  // file of bounded size, read whole, then parsed.
  // A file the study names (relative to the study file), read whole within `max_bytes` and
  // noted in Study::inputs with its fingerprint; nullopt after reporting why at `at`.
  struct InputText {
    std::filesystem::path path;  // absolute
    std::string text;
  };
  std::optional<InputText> ReadInputFile(const std::string& file, const std::string& key, const Where& at,
                                         std::uintmax_t max_bytes);
  void ReadPoints(const InputText& input, const Where& at, SolverRun& run);

  // The problem's shape as the file states it: each [[constraint]] table an equality when
  // its lower and upper are the same number, an inequality otherwise.
  ProblemShape ShapeFromFile() const;

  // The back-end exists, is built in, and can handle this study's constraints and budget.
  void CheckBackend(const SolverRun& run, const SolverSection& t, const std::string& what);

  void ReadReference();

  // "evaluator.output_unit" against the evaluators in use (or a default instance).
  std::optional<Metric> MetricByLabel(const std::string& label, const Where& at);

  void ReadComparison();

  // [verification]: samples_factor and seed_offset, checked against every Monte-Carlo
  // evaluator in use (the multiplied samples and moved seeds within their settings' ranges).
  void ReadVerification();

  void CollectMetrics();

  StudySpec& Resolved() { return s_.resolved; }

  Reader& r_;
  const StudySpec& spec_;
  Study& s_;
  std::optional<std::vector<double>> start_;  // the parameters at the design's start, if the robot passed
  struct SettingsSource {  // where an evaluator's settings are written
    std::string what;
    Where at;
    std::map<std::string, Where> where;
  };
  std::map<std::size_t, SettingsSource> evaluator_sources_;  // by index into Study::evaluators
  std::map<std::size_t, SettingsSource> analysis_sources_;   // by index into Study::analyses
  bool design_failed_ = false;
};

}  // namespace rehabopt::study_loading
