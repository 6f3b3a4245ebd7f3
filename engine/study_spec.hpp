#pragma once
// A study file as the user wrote it: one plain struct per table, each value in the file's
// own units with where it stands. ReadStudySpec (engine/study_spec_reader.cpp) makes it from
// TOML, checking keys and types; the builder turns it into a Study (SI conversion happens
// there, once) and fills the defaults into a copy, which SpecText (engine/study_spec_writer.cpp)
// writes back as study.resolved.toml. docs/study-format.md is the schema.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace rehabopt {

// A position in the study file; line 0: not in the file (a default rehabopt filled in, or
// a swept value).
struct Where {
  std::uint32_t line = 0, column = 0;
  bool in_file() const { return line > 0; }
};

// A value the file writes, and where.
template <typename T>
struct Written {
  T value{};
  Where at;
  // Specifications compare by what they say, not where: a written and re-read file is equal.
  friend bool operator==(const Written& a, const Written& b) { return a.value == b.value; }
};

struct SpecEntry;

// A value of a key whose type the schema leaves to what the key turns out to be: a problem
// parameter (a number or an expression), an evaluator's setting (a number, numbers or a
// file), a back-end option, a swept key's values.
struct SpecValue {
  enum class Type { kInteger, kFloat, kString, kBoolean, kArray, kTable, kOther };
  Type type = Type::kOther;
  double number = 0;         // kInteger and kFloat
  std::int64_t integer = 0;  // kInteger
  std::string text;          // kString
  bool boolean = false;      // kBoolean
  std::vector<SpecValue> items;    // kArray
  std::vector<SpecEntry> entries;  // kTable (inline: options = { ... }, a range { from, to, step })
  Where at;

  bool is_number() const { return type == Type::kInteger || type == Type::kFloat; }
  static SpecValue Float(double v);
  static SpecValue Integer(std::int64_t v);
  static SpecValue String(std::string s);
  // One number as a float, several as an array of floats.
  static SpecValue Numbers(const std::vector<double>& v, bool array);
  friend bool operator==(const SpecValue&, const SpecValue&);
};

struct SpecEntry {
  std::string key;
  Where key_at;
  SpecValue value;
  friend bool operator==(const SpecEntry& a, const SpecEntry& b) { return a.key == b.key && a.value == b.value; }
};

// The entry of `key` in `entries`, or null.
const SpecEntry* FindEntry(const std::vector<SpecEntry>& entries, const std::string& key);
SpecEntry* FindEntry(std::vector<SpecEntry>& entries, const std::string& key);
// Sets `key`: where it stands, or added after the file's entries, in name order.
void SetEntry(std::vector<SpecEntry>& entries, const std::string& key, SpecValue value);

// A table the file writes [name] (or [[name]] / inline): where its header stands.
struct SpecTable {
  Where at;
  friend bool operator==(const SpecTable&, const SpecTable&) { return true; }  // where, not what
};

struct StudySection : SpecTable {
  std::optional<Written<std::string>> name, description;
  std::optional<Written<std::int64_t>> seed;
  friend bool operator==(const StudySection&, const StudySection&) = default;
};

// [problem]: its kind, and every other key (shape keys, parameters: numbers or
// expressions) in the file's order.
struct ProblemSection : SpecTable {
  std::optional<Written<std::string>> kind;
  std::vector<SpecEntry> values;
  friend bool operator==(const ProblemSection&, const ProblemSection&) = default;
};

struct DesignSection : SpecTable {
  std::optional<Written<std::string>> name;
  std::optional<Written<double>> lower, upper, initial, grid_step;
  friend bool operator==(const DesignSection&, const DesignSection&) = default;
};

// A table that names an evaluator: its other keys are that evaluator's settings.
struct EvaluatorSection : SpecTable {
  std::optional<Written<std::string>> evaluator, output;
  std::vector<SpecEntry> settings;
  friend bool operator==(const EvaluatorSection&, const EvaluatorSection&) = default;
};

struct ObjectiveSection : EvaluatorSection {
  std::optional<Written<std::string>> sense;
  friend bool operator==(const ObjectiveSection&, const ObjectiveSection&) = default;
};

struct ConstraintSection : EvaluatorSection {
  std::optional<Written<double>> lower, upper;
  friend bool operator==(const ConstraintSection&, const ConstraintSection&) = default;
};

struct ResidualSection : EvaluatorSection {
  std::optional<Written<double>> target, scale;
  friend bool operator==(const ResidualSection&, const ResidualSection&) = default;
};

struct AnalysisSection : SpecTable {
  std::optional<Written<std::string>> kind;
  std::vector<SpecEntry> settings;
  friend bool operator==(const AnalysisSection&, const AnalysisSection&) = default;
};

struct ParetoSection : SpecTable {
  std::optional<Written<std::string>> method, polish_backend;
  std::optional<Written<std::int64_t>> points, polish_points, polish_evaluations;
  friend bool operator==(const ParetoSection&, const ParetoSection&) = default;
};

struct SolverSection : SpecTable {
  std::optional<Written<std::string>> backend, finite_difference, on_evaluation_failure, points_file, local, starts;
  std::optional<Written<double>> xtol_rel, ftol_rel, ftol_abs, max_time_s, constraint_tolerance, failure_penalty,
      merge_tolerance;
  std::optional<Written<std::int64_t>> max_evaluations, evaluation_retries, grid_points, designs;
  std::optional<Written<bool>> scramble;
  // `designs` under its old name, `samples` (a warning; written back as designs).
  std::optional<Written<std::int64_t>> samples;
  std::optional<SpecTable> options_table;  // options = { ... }: handed to the back-end
  std::vector<SpecEntry> options;
  friend bool operator==(const SolverSection&, const SolverSection&) = default;
};

// [requirements]: settings stated once for every evaluator and analysis that declares them
// (engine/study_requirements.hpp).
struct RequirementsSection : SpecTable {
  std::vector<SpecEntry> values;
  friend bool operator==(const RequirementsSection&, const RequirementsSection&) = default;
};

// [reference]: a label and one value per design variable (keys the design decides).
struct ReferenceSection : SpecTable {
  std::optional<Written<std::string>> label;
  std::vector<SpecEntry> values;
  friend bool operator==(const ReferenceSection&, const ReferenceSection&) = default;
};

// [comparison]: lists of metrics under maximize / minimize (or maximise / minimise).
struct ComparisonSection : SpecTable {
  struct List {
    std::string key;  // as written
    Where key_at, at;
    std::vector<Written<std::string>> metrics;
    friend bool operator==(const List& a, const List& b) { return a.key == b.key && a.metrics == b.metrics; }
  };
  std::vector<List> lists;
  friend bool operator==(const ComparisonSection&, const ComparisonSection&) = default;
};

struct VerificationSection : SpecTable {
  std::optional<Written<std::int64_t>> samples_factor, seed_offset;
  friend bool operator==(const VerificationSection&, const VerificationSection&) = default;
};

// [run]: written by rehabopt into study.resolved.toml; it describes a run, not the study.
struct RunSection : SpecTable {
  std::optional<Written<std::string>> rehabopt_version, started_utc, host;
  std::optional<Written<std::int64_t>> threads, hardware_threads;
  std::vector<SpecEntry> sweep;  // each swept key as written, and this study's value
  std::vector<SpecEntry> other;  // what an earlier version wrote there, kept as it was
  friend bool operator==(const RunSection&, const RunSection&) = default;
};

// [sweep]: each key with its values (a list, or a range table); [sweep.solver]'s keys as
// "solver.<key>".
struct SweepSection : SpecTable {
  std::vector<SpecEntry> keys;
  friend bool operator==(const SweepSection&, const SweepSection&) = default;
};

// Tables a file may write once ([name]) or several times ([[name]]).
template <typename T>
struct SpecTables {
  std::vector<T> items;
  bool array = false;  // written [[name]]
  Where at;
  bool empty() const { return items.empty(); }
  friend bool operator==(const SpecTables& a, const SpecTables& b) { return a.items == b.items && a.array == b.array; }
};

struct StudySpec : SpecTable {  // at: the file itself
  std::optional<StudySection> study;
  std::optional<ProblemSection> problem;
  std::optional<SweepSection> sweep;
  std::optional<RequirementsSection> requirements;
  SpecTables<DesignSection> design;
  SpecTables<ObjectiveSection> objective;
  SpecTables<ResidualSection> residual;
  SpecTables<ConstraintSection> constraint;
  SpecTables<SolverSection> solver;
  SpecTables<AnalysisSection> analysis;
  std::optional<ParetoSection> pareto;
  std::optional<ReferenceSection> reference;
  std::optional<ComparisonSection> comparison;
  std::optional<VerificationSection> verification;
  std::optional<RunSection> run;
  friend bool operator==(const StudySpec&, const StudySpec&) = default;
};

// The study as TOML text (engine/study_spec_writer.cpp): tables and keys in the order of
// the file they came from, those rehabopt added after them (by name); every number in its
// shortest form that reads back as the same double (0.85, not 0.84999999999999998).
std::string SpecText(const StudySpec& spec);

}  // namespace rehabopt
