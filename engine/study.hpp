#pragma once
// A study file (TOML), loaded strictly: unknown keys, wrong types, out-of-range and
// non-finite values are errors that name the file, line, key and expected form. Every
// error in a file is reported, not only the first. docs/study-format.md is the schema.
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "engine/derived_parameters.hpp"
#include "engine/study_spec.hpp"
#include "evaluators/analysis.hpp"
#include "evaluators/registry.hpp"
#include "problems/registry.hpp"
#include "solvers/registry.hpp"
#include "solvers/solver.hpp"

namespace rehabopt {

// Every problem found in a study file, each "file:line:column: message".
class StudyError : public std::runtime_error {
 public:
  explicit StudyError(std::vector<std::string> issues, int unavailable_backends = 0);
  const std::vector<std::string>& issues() const { return issues_; }
  // True when the file is fine except that it asks for back-ends this build lacks.
  bool only_unavailable_backends() const {
    return unavailable_backends_ > 0 && unavailable_backends_ == static_cast<int>(issues_.size());
  }

 private:
  std::vector<std::string> issues_;
  int unavailable_backends_ = 0;
};

struct DesignVariable {
  std::string name;  // as written, with its unit: "alpha_deg"
  Unit unit;
  int parameter;     // index into the problem's parameters
  double lower, upper, initial;     // SI
  std::optional<double> grid_step;  // SI
};

// One evaluator with its settings; objectives, constraints and metrics share instances.
struct EvaluatorUse {
  const EvaluatorSpec* spec;
  Settings settings;  // SI, every declared setting
  std::shared_ptr<const Evaluator> evaluator;
};

// One output of one evaluator, with the unit the study (and the report) writes it in.
struct Metric {
  int evaluator;  // into Study::evaluators
  int output;     // into that evaluator's outputs
  std::string label;  // "singular_flexion_angle.angle_deg"
  Unit unit;
};

struct Constraint {
  Metric metric;
  double lower, upper;  // SI, +-inf for one-sided
};

// Least squares: ((metric - target) / scale)^2 summed over the residuals is the objective.
struct Residual {
  Metric metric;
  double target;  // SI
  double scale;   // SI, > 0
};

// Multi-objective studies: how optimiser back-ends sweep the front.
struct ParetoSettings {
  enum class Method { kWeightedSum, kEpsilonConstraint };
  Method method = Method::kWeightedSum;
  int points = 11;  // per objective axis (weights or epsilon levels), anchors included
  // After the runs, up to polish_points members of the front, spread along the first
  // objective, are each refined by an epsilon-constraint local solve from them (0: none).
  int polish_points = 11;
  // Derivative-free: objectives with kinks (the GH margin at its largest) stall gradient methods.
  std::string polish_backend = "nlopt:LN_COBYLA";
  int polish_evaluations = 200;  // per member
};

struct SolverRun {
  std::string backend;
  SolverOptions options;
  int grid_points = 11;  // per variable without grid_step (grid, and grid starts)
  int designs = 64;      // drawn by lhs and sobol; the number of multi-start starts
  bool scramble = true;  // sobol: digital shift drawn from the seed
  Eigen::MatrixXd points;  // points: the designs of points_file (SI), one per row
  // The points it evaluates: a sampling back-end's, or a multi-start's starts (none for an
  // optimiser on its own).
  std::optional<Sampler> sampler;
  bool multistart() const { return backend == kMultiStart; }
  // multistart only:
  std::string local;             // the local back-end
  std::string starts = "sobol";  // grid, lhs, sobol or points
  double merge_tolerance = 1e-4; // optima closer than this (share of each range) are one
};

struct ReferencePoint {
  std::string label;
  std::vector<double> x;  // SI, one per design variable
};

// One [[analysis]] table: the analysis, built from its settings.
struct AnalysisUse {
  const AnalysisSpec* spec;
  Settings settings;
  std::shared_ptr<const Analysis> analysis;
};

// [verification]: each run's best feasible design and the reference evaluated again with
// every Monte-Carlo evaluator's samples multiplied by samples_factor and its seed moved by
// seed_offset: an estimate independent of the samples the search was run on, and finer.
struct Verification {
  int samples_factor = 10;
  std::int64_t seed_offset = 1;
};

struct Study {
  std::string file;
  std::string name;
  std::string description;
  std::shared_ptr<const ProblemSpec> problem;  // its kind at the shape [problem] gives
  std::vector<double> parameters;  // SI; design-variable and derived slots are set per design
  // The parameters [problem] gives as expressions; null when there are none.
  std::shared_ptr<const ParameterExpressions> derived;
  std::vector<DesignVariable> design;
  std::vector<EvaluatorUse> evaluators;
  Metric objective;  // for least squares: label "sum_of_squares", evaluator -1
  bool maximize = false;
  std::vector<Residual> residuals;  // non-empty for a least-squares study
  // Two or more for a multi-objective study ([[objective]] tables; `objective` is the
  // first), with whether each is maximised.
  std::vector<std::pair<Metric, bool>> objectives;
  ParetoSettings pareto;
  std::vector<Constraint> constraints;
  std::vector<SolverRun> solvers;
  std::uint64_t seed = 1;
  std::optional<ReferencePoint> reference;
  // Metrics in which a design must be at least as good to dominate the reference.
  std::vector<std::pair<Metric, bool /*maximize*/>> dominance;
  std::vector<AnalysisUse> analyses;
  std::optional<Verification> verification;
  // Every metric of every evaluator in use: the columns of the record.
  std::vector<Metric> metrics;
  StudySpec resolved;  // the study as the file says it, with every default filled in
  // A study of a [sweep]: each swept key as written (b_mm, load_N, solver.designs) and
  // this study's value as written (one number, or a setting's numbers); study.resolved.toml
  // keeps them in [run] sweep, so a resumed run knows them.
  struct Swept {
    std::string key;
    std::vector<double> value;
    bool whole = false;  // an integer setting of the solver
  };
  std::vector<Swept> swept;
  // The files the study reads besides itself (points, targets, population, trajectory
  // tables), absolute, with the fingerprint of the contents it read: a resume refuses to go
  // on when one has changed.
  struct InputFile {
    std::string path;
    std::string fingerprint;
    bool operator==(const InputFile&) const = default;
  };
  std::vector<InputFile> inputs;
  // What the file says in a way that still works but should change (an old key name), each
  // as "file:line:column: message"; the commands print them.
  std::vector<std::string> warnings;
};

// The folder of <output-dir> that holds batch folders (batch/<id>/): no study may be named so.
inline constexpr const char* kBatchFolder = "batch";

// What a study file may hold (docs/study-format.md, "Limits"): anything that grows with
// the input is bounded, and checked at load, before anything runs.
struct StudyLimits {
  static constexpr std::size_t kFileBytes = 1 << 20;  // a study file, and the parsed document's
  static constexpr int kKeyParts = 16;                 // dotted parts of one key or table header
  static constexpr int kNesting = 32;                  // arrays and inline tables inside each other
  static constexpr int kKeys = 20000;                  // keys and table headers of a file
  static constexpr int kNameLength = 200;              // [study] name (a folder name), sweep suffixes included
  static constexpr std::int64_t kEvaluations = 1000000;  // of one solver run (max_evaluations, grid nodes, samples)
  static constexpr int kParetoPoints = 1000;           // [pareto] points per objective axis
  static constexpr int kParetoSubproblems = 10000;     // sub-problems of one front
  static constexpr int kRetries = 100;                 // evaluation_retries
  static constexpr std::uintmax_t kPointsFileBytes = 64u << 20;  // points_file
  static constexpr int kStudies = 10000;               // studies of one [sweep]
};

// The problem's parameters (SI) at design x (SI, one per design variable): the fixed ones,
// x in the design slots, the derived ones evaluated. Returns "" or why not (a derived value
// not finite or outside its range).
std::string ParametersAt(const Study& study, std::span<const double> x, std::vector<double>& params);

// The study with every Monte-Carlo evaluator's samples multiplied and seed moved as its
// [verification] says (the loader has checked that the products stay within the settings'
// ranges).
Study VerificationStudy(const Study& study);

// The grid nodes of one design variable for a grid run (SI).
std::vector<double> GridAxisFor(const DesignVariable& d, const SolverRun& run);

// A name that can name a results folder: 1 to kNameLength letters, digits, '_', '-' or '.',
// not starting with '.' (so not '.', '..' or hidden), without a separator.
bool IsFolderName(const std::string& name);

// The designs of a points file (SI, one row each): CSV whose header names every design
// variable as the study writes it, one design per line in those units, each within its
// bounds; at most StudyLimits::kEvaluations. std::invalid_argument names the line.
Eigen::MatrixXd ParsePointsCsv(std::string_view text, const std::vector<DesignVariable>& design,
                               const std::string& file_name);

// The studies of a file: one, or with a [sweep] one per combination of the swept values
// (the last key varying fastest), each named "<name>.<key>-<value>".
std::vector<Study> LoadStudies(const std::filesystem::path& path);
std::vector<Study> ParseStudies(std::string_view text, const std::string& file_name);
// Exactly one study: a file with a [sweep] of several is an error that says how to run it.
Study LoadStudy(const std::filesystem::path& path);
Study ParseStudy(std::string_view text, const std::string& file_name);

}  // namespace rehabopt
