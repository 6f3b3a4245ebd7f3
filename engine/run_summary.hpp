#pragma once
// What a run found, as one typed value: RunStudy builds it, summary.json is its JSON (one
// writer, one reader, here), and the terminal table, summary.md, the HTML report and batch
// comparisons render it. Numbers are in the study's units (the units their names end in);
// a number that is not finite is written as JSON null and read back as NaN (a bound as
// -inf or +inf).
#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace rehabopt {

// A metric and its direction (objectives, dominance and Pareto metrics).
struct SummaryGoal {
  std::string metric;  // "tension_feasibility.margin_N"
  bool maximize = false;
  std::string sense() const { return maximize ? "maximize" : "minimize"; }
  bool operator==(const SummaryGoal&) const = default;
};

// Every metric the study reports, with its quantity and the unit its name ends in.
struct SummaryMetric {
  std::string name;      // "workspace_area.closure_area_m2"
  std::string quantity;  // "area"
  std::string unit;      // "m2"; empty when dimensionless
  bool operator==(const SummaryMetric&) const = default;
};

struct SummaryBounds {
  std::string metric;
  double lower = -INFINITY, upper = INFINITY;  // infinite: one-sided
  bool operator==(const SummaryBounds&) const = default;
};

struct SummaryConstraintValue {
  std::string metric;
  double value = 0;
  double lower = -INFINITY, upper = INFINITY;
  bool satisfied = false;  // within the run's constraint tolerance
  bool operator==(const SummaryConstraintValue&) const = default;
};

using NamedValues = std::map<std::string, double>;  // name -> value, sorted as summary.json writes

// A design the summary reports: a run's best, a multi-start's distinct optimum, the reference.
struct SummaryPoint {
  std::string label;
  NamedValues design;
  NamedValues derived;  // NaN: the derived parameters could not be evaluated there
  bool ok = true;       // the evaluation succeeded; otherwise `message` says why
  std::string message;
  double objective = NAN, violation = NAN;  // NaN when !ok
  bool feasible = false;
  std::vector<SummaryConstraintValue> constraints;  // in the study's order; empty when !ok
  NamedValues metrics;
  bool reference = false;
  std::optional<int> starts;  // a distinct optimum: how many starts reached it
  // A [verification] point: evaluated with the Monte-Carlo samples multiplied by this.
  std::optional<int> samples_factor;
  bool operator==(const SummaryPoint&) const = default;
};

// A grid run's feasible region (the paper's Fig. 5).
struct FeasibleRegion {
  std::int64_t nodes = 0, feasible_nodes = 0;
  double feasible_fraction = 0;
  std::string measure_unit;  // "deg*deg"; empty when no variable varies
  NamedValues cell;          // grid step of each varying variable
  std::map<std::string, std::pair<double, double>> extents;  // over the feasible nodes
  std::optional<double> measure, measure_uncertainty;        // with the whole grid only
  bool operator==(const FeasibleRegion&) const = default;
};

struct MultiStartStart {
  NamedValues start;
  std::string termination;
  std::int64_t evaluations = 0;
  std::optional<double> objective;  // with the start's best, when it has one
  std::optional<bool> feasible;
  bool operator==(const MultiStartStart&) const = default;
};

struct SummaryRun {
  std::string backend;  // "grid", "nlopt:LN_COBYLA", "multistart:ipopt", "weighted_sum:ipopt", ...
  std::string termination, termination_text, message;
  std::int64_t evaluations = 0, failed_evaluations = 0;
  double wall_time_s = 0;
  std::optional<SummaryPoint> best;
  std::optional<FeasibleRegion> feasible_region;
  // A multi-start run: its distinct optima (points with `starts`) and its starts.
  std::vector<SummaryPoint> distinct_optima;
  std::vector<MultiStartStart> starts;
  bool multistart = false;
  std::optional<std::int64_t> pareto_front_size;
  bool operator==(const SummaryRun&) const = default;
};

// A swept key's value in this study: one number, a whole number (a solver count) or a
// setting's numbers.
struct SweptValue {
  std::vector<double> values;
  bool whole = false;
  bool operator==(const SweptValue&) const = default;
};

struct SummaryStudy {
  std::string name, description, file, problem;
  std::uint64_t seed = 0;
  int threads = 0;
  std::string rehabopt_version, started_utc, results_dir;
  std::map<std::string, SweptValue> sweep;
  bool resumed = false;
  bool operator==(const SummaryStudy&) const = default;
};

struct SummaryDesignVariable {
  std::string name;
  double lower = 0, upper = 0, initial = 0;
  bool operator==(const SummaryDesignVariable&) const = default;
};

struct SummaryDerived {
  std::string name, expression;
  bool operator==(const SummaryDerived&) const = default;
};

struct SummaryRecord {
  std::string file;
  std::int64_t computed = 0, served_from_record = 0, history_rows = 0;
  std::optional<std::string> csv;  // none: the history is too long for a CSV (rehabopt export)
  bool operator==(const SummaryRecord&) const = default;
};

// A member of the Pareto front, or one that dominates the reference.
struct FrontMember {
  std::string run;
  NamedValues design;
  NamedValues objectives;  // empty in dominating_front_points
  bool operator==(const FrontMember&) const = default;
};

struct ReferenceDominance {
  std::string reference;
  std::vector<SummaryGoal> metrics;
  bool dominated = false;
  std::int64_t dominating_evaluations = 0, feasible_evaluations = 0;
  std::vector<std::string> dominated_by_reported_points;
  std::optional<std::vector<FrontMember>> dominating_front_points;  // multi-objective studies
  bool operator==(const ReferenceDominance&) const = default;
};

struct ParetoSummary {
  std::string method;  // weighted_sum or epsilon_constraint
  int points = 0;      // per objective axis
  std::vector<SummaryGoal> objectives;
  std::int64_t feasible_evaluations = 0;
  std::vector<FrontMember> front;  // along the first objective
  // The front's hypervolume (pagmo's) in the objectives' units, up to `reference` (each
  // objective's worst value on the front, a tenth of the front's span further out), and
  // each run's own front's up to the same point. Absent in a build without pagmo.
  struct Hypervolume {
    double value = 0.0;
    NamedValues reference;  // by objective
    NamedValues runs;       // by run
    // Where each run's front is better: its hypervolume within each of kFrontStretches equal
    // stretches of the first objective's range on the combined front (from its best end).
    std::map<std::string, std::vector<double>> stretches;  // by run
    bool operator==(const Hypervolume&) const = default;
  };
  static constexpr int kFrontStretches = 5;
  std::optional<Hypervolume> hypervolume;
  bool operator==(const ParetoSummary&) const = default;
};

// One analysis at one design.
struct SummaryAnalysis {
  std::string kind, name, at;  // name: the kind, or "<kind>#2" for its second use
  std::optional<std::string> error;
  NamedValues values;              // NaN: no value
  std::vector<std::string> files;  // its tables, CSV files in the results folder
  bool operator==(const SummaryAnalysis&) const = default;
};

struct RunSummary {
  SummaryStudy study;
  std::vector<SummaryDesignVariable> design_variables;
  std::vector<SummaryDerived> derived_parameters;
  SummaryGoal objective;
  std::vector<SummaryBounds> constraints;
  std::vector<SummaryMetric> metrics;
  std::vector<SummaryRun> runs;
  std::optional<SummaryRecord> record;  // none: an analysis study evaluates no designs
  std::vector<SummaryPoint> points;     // each run's best, the reference, then their [verification] evaluations
  std::optional<ParetoSummary> pareto;
  std::optional<ReferenceDominance> reference_dominance;
  std::vector<SummaryAnalysis> analyses;
  bool interrupted = false;
  int exit_code = 0;
  bool operator==(const RunSummary&) const = default;

  // The best feasible point of the runs (not the reference, not a verification), or none.
  const SummaryPoint* BestFeasible() const;
  const SummaryPoint* Reference() const;  // as the search evaluated it
};

class JsonNode;  // engine/json_reader.hpp

nlohmann::json ToJson(const RunSummary& s);
// Throws RecordError naming `where` (the file) and the key that is missing or of the wrong
// type.
RunSummary RunSummaryFromJson(const nlohmann::json& j, const std::string& where);
// The parts that batch.json shares.
nlohmann::json ToJson(const SummaryPoint& p);
nlohmann::json ToJson(const SummaryGoal& g);
nlohmann::json ToJson(const std::map<std::string, SweptValue>& sweep);
SummaryPoint ReadSummaryPoint(const JsonNode& n);
SummaryGoal ReadSummaryGoal(const JsonNode& n);
std::map<std::string, SweptValue> ReadSweep(const JsonNode& n);
// A results folder's summary.json.
RunSummary ReadRunSummary(const std::filesystem::path& file);

}  // namespace rehabopt
