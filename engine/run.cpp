#include "engine/run.hpp"

#include <tbb/global_control.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <cmath>
#include <fstream>
#include <map>
#include <numeric>
#include <sstream>
#include <thread>

#include "engine/evaluation_ranks.hpp"
#include "engine/files.hpp"
#include "engine/pareto.hpp"
#include "engine/progress.hpp"
#include "engine/record.hpp"
#include "engine/run_analyses.hpp"
#include "engine/run_solvers.hpp"
#include "engine/report.hpp"
#include "engine/study_problem.hpp"
#include "engine/version.hpp"
#include "solvers/pareto.hpp"
#include "solvers/registry.hpp"


namespace rehabopt {
namespace {

std::string HostName() {
  char buf[256] = {};
  return gethostname(buf, sizeof buf - 1) == 0 ? buf : "unknown";
}

// The folder a run writes, owned by this process from here on: a new one, the one asked for
// (new or empty), or the one resumed. `created`: this run made it.
std::filesystem::path RunDirectory(const Study& study, const RunOptions& options, std::optional<FolderLock>& lock,
                                   bool& created) {
  namespace fs = std::filesystem;
  std::error_code ec;
  created = false;
  if (options.resume) {
    if (!fs::is_directory(options.results_dir, ec)) {
      throw RecordError(options.results_dir.string() + ": no such results folder to resume");
    }
    // Checked before the folder is locked: a folder that cannot be resumed is left as it was.
    const fs::path record = options.results_dir / EvaluationRecord::kFileName;
    if (!study.solvers.empty() && !fs::is_regular_file(record, ec)) {
      throw RecordError(record.string() + (fs::exists(record, ec) ? " is not a regular file" : " does not exist") +
                        ": not a results folder of a run that can be resumed");
    }
    lock.emplace(options.results_dir);
    return options.results_dir;
  }
  if (options.results_dir.empty()) {
    const fs::path dir = CreateNewFolder(options.output_dir / study.name, UtcNow("%Y%m%dT%H%M%SZ"));
    created = true;
    lock.emplace(dir);
    return dir;
  }
  created = !fs::exists(options.results_dir, ec);
  fs::create_directories(options.results_dir, ec);
  if (ec) ThrowWriteError(options.results_dir, "cannot create the results folder", ec.value());
  lock.emplace(options.results_dir);
  for (const auto& entry : fs::directory_iterator(options.results_dir)) {
    if (entry.path().filename() != FolderLock::kFileName) {
      throw RecordError(options.results_dir.string() + ": the results folder is not empty (resume it with --resume)");
    }
  }
  return options.results_dir;
}

NamedValues DesignValues(const Study& s, const std::vector<double>& x) {
  NamedValues d;
  for (std::size_t i = 0; i < s.design.size(); ++i) d[s.design[i].name] = FromSi(x[i], s.design[i].unit);
  return d;
}

// `tolerance`: the run's constraint tolerance, so that "satisfied" agrees with "feasible".
SummaryPoint MakePoint(const Study& s, const StudyProblem& p, const std::string& label, const std::vector<double>& x,
                       const PointValue& v, double violation, bool feasible, double tolerance) {
  SummaryPoint point;
  point.label = label;
  point.design = DesignValues(s, x);
  point.ok = v.status.ok();
  if (s.derived) {
    std::vector<double> params;
    const bool ok = ParametersAt(s, x, params).empty();
    for (const auto& dp : s.derived->derived()) {
      if (!dp.by_default) point.derived[dp.key] = ok ? FromSi(params[dp.parameter], dp.unit) : NAN;
    }
  }
  if (!point.ok) {
    point.message = v.status.message;
    return point;
  }
  point.objective = FromSi(v.objective, s.objective.unit);
  point.feasible = feasible;
  point.violation = violation;
  for (std::size_t i = 0; i < s.constraints.size(); ++i) {
    const Constraint& c = s.constraints[i];
    const Unit& u = c.metric.unit;
    const double g = v.constraints[i];
    point.constraints.push_back({c.metric.label, FromSi(g, u), FromSi(c.lower, u), FromSi(c.upper, u),
                                 g >= c.lower - tolerance && g <= c.upper + tolerance});
  }
  for (const Metric& m : s.metrics) point.metrics[m.label] = FromSi(v.outputs[p.OutputIndex(m)], m.unit);
  return point;
}

// Over the grid: how many nodes are feasible, the measure of the region they cover (the
// trapezoid rule, with the uncertainty of its boundary cells) and the extent of each design
// variable over them (the paper's Fig. 5 region). The measure needs the whole grid.
FeasibleRegion FeasibleRegionOf(const Study& s, const SolverRun& run, const SolveResult& r) {
  int feasible = 0;
  std::vector<double> lo(s.design.size(), INFINITY), hi(s.design.size(), -INFINITY);
  std::vector<char> inside;
  for (const Evaluation& e : r.history) {
    inside.push_back(e.feasible ? 1 : 0);
    if (!e.feasible) continue;
    ++feasible;
    for (std::size_t i = 0; i < s.design.size(); ++i) {
      lo[i] = std::min(lo[i], e.x[i]);
      hi[i] = std::max(hi[i], e.x[i]);
    }
  }
  std::vector<std::vector<double>> axes;
  std::size_t nodes = 1;
  FeasibleRegion region;
  for (const DesignVariable& d : s.design) {
    axes.push_back(GridAxisFor(d, run));
    nodes *= axes.back().size();
    for (double& v : axes.back()) v = FromSi(v, d.unit);  // the measure in the study's units
    if (axes.back().size() > 1) {
      if (!region.measure_unit.empty()) region.measure_unit += '*';
      region.measure_unit += d.unit.suffix.empty() ? std::string_view("1") : d.unit.suffix;
      region.cell[d.name] = axes.back()[1] - axes.back()[0];
    }
  }
  for (std::size_t i = 0; feasible > 0 && i < s.design.size(); ++i) {
    region.extents[s.design[i].name] = {FromSi(lo[i], s.design[i].unit), FromSi(hi[i], s.design[i].unit)};
  }
  const int total = static_cast<int>(r.history.size());
  region.nodes = total;
  region.feasible_nodes = feasible;
  region.feasible_fraction = total ? static_cast<double>(feasible) / total : 0.0;
  if (inside.size() == nodes) {
    const GridMeasure m = MeasureOnGrid(axes, inside);
    region.measure = m.measure;
    region.measure_uncertainty = m.uncertainty;
  }
  return region;
}

// A feasible evaluation that may lie on the Pareto front.
struct FrontCandidate {
  std::string run;
  std::vector<double> x;
  PointValue value;
};

// The non-dominated members of pool[subset], in the study's objectives.
std::vector<std::size_t> FrontOf(const StudyProblem& p, const std::vector<FrontCandidate>& pool,
                                 const std::vector<std::size_t>& subset) {
  std::vector<std::vector<double>> f;
  for (std::size_t i : subset) f.push_back(p.MinimisedObjectives(pool[i].value));
  std::vector<std::size_t> out;
  for (int k : NonDominated(f, std::vector<bool>(f.size(), true))) out.push_back(subset[k]);
  return out;
}

// Up to `count` members of the front over every run's feasible evaluations, evenly spread
// along the first objective (both ends included), with their values.
std::vector<std::pair<std::vector<double>, PointValue>> PolishMembers(const StudyProblem& p,
                                                                      const std::vector<FrontCandidate>& pool, int count) {
  std::vector<std::size_t> all(pool.size());
  std::iota(all.begin(), all.end(), std::size_t{0});
  std::vector<std::size_t> front = FrontOf(p, pool, all);
  std::stable_sort(front.begin(), front.end(), [&](std::size_t a, std::size_t b) {
    return p.MinimisedObjectives(pool[a].value)[0] < p.MinimisedObjectives(pool[b].value)[0];
  });
  std::vector<std::pair<std::vector<double>, PointValue>> out;
  const std::size_t n = front.size(), want = std::min<std::size_t>(n, static_cast<std::size_t>(count));
  for (std::size_t i = 0; i < want; ++i) {
    const std::size_t at = want == 1 ? 0 : (i * (n - 1) + (want - 1) / 2) / (want - 1);
    out.emplace_back(pool[front[at]].x, pool[front[at]].value);
  }
  return out;
}

// Is `a` at least as good as `b` in every metric and better in one?
bool DominatesInMetrics(const Study& s, const StudyProblem& p, const PointValue& a, const PointValue& b) {
  bool strictly = false;
  for (const auto& [m, maximize] : s.dominance) {
    const double va = a.outputs[p.OutputIndex(m)], vb = b.outputs[p.OutputIndex(m)];
    const double gain = maximize ? va - vb : vb - va;
    const double tol = 1e-12 * (1.0 + std::abs(vb));
    if (gain < -tol) return false;
    if (gain > tol) strictly = true;
  }
  return strictly;
}

// What the runs leave for the summary's comparisons.
struct Collected {
  struct Best {
    std::string label;
    std::vector<double> x;
    PointValue value;
  };
  std::vector<PointValue> candidates;  // every feasible non-probe evaluation, for dominance
  std::vector<Best> feasible_bests;    // each run's best, when feasible
  std::vector<FrontCandidate> front_pool;  // multi-objective: every feasible evaluation
  bool any_failure = false;
  bool any_feasible = false;
};

void AddMultiStart(const Study& study, const StudyProblem& problem, const SolverRun& run, const SolveResult& r,
                   SummaryRun& out) {
  out.multistart = true;
  for (const auto& o : r.optima) {
    const Evaluation& e = r.history[o.best_index];
    SummaryPoint& p = out.distinct_optima.emplace_back(
        MakePoint(study, problem, "optimum", e.x, e.value, e.violation, e.feasible, run.options.constraint_tolerance));
    p.starts = static_cast<int>(o.starts.size());
  }
  for (const auto& lr : r.local_runs) {
    MultiStartStart& s = out.starts.emplace_back(
        MultiStartStart{DesignValues(study, lr.start), std::string(TerminationName(lr.termination)), lr.evaluations, {}, {}});
    if (lr.best_index >= 0) {
      s.objective = FromSi(r.history[lr.best_index].value.objective, study.objective.unit);
      s.feasible = r.history[lr.best_index].feasible;
    }
  }
}

// One run's summary entry; its evaluations go into `c` for the comparisons.
SummaryRun MakeRun(const Study& study, const StudyProblem& problem, const SolverRun& run, const std::string& label,
                   const SolveResult& r, Collected& c) {
  SummaryRun rj;
  rj.backend = label;
  rj.termination = std::string(TerminationName(r.termination));
  rj.termination_text = std::string(TerminationText(r.termination));
  rj.message = r.message;
  rj.evaluations = r.num_evaluations;
  rj.failed_evaluations =
      std::count_if(r.history.begin(), r.history.end(), [](const Evaluation& e) { return !e.value.status.ok(); });
  rj.wall_time_s = r.wall_seconds;
  if (r.has_best()) {
    const Evaluation& b = r.best();
    rj.best = MakePoint(study, problem, label + " best", b.x, b.value, b.violation, b.feasible,
                        run.options.constraint_tolerance);
    c.any_feasible = c.any_feasible || b.feasible;
    if (b.feasible) c.feasible_bests.push_back({label + " best", b.x, b.value});
  }
  if (run.sampler == Sampler::kGrid && !run.multistart()) rj.feasible_region = FeasibleRegionOf(study, run, r);
  if (run.multistart()) AddMultiStart(study, problem, run, r, rj);
  c.any_failure = c.any_failure || IsFailure(r.termination);
  std::vector<std::size_t> mine;
  for (const Evaluation& e : r.history) {
    if (!e.feasible || e.for_gradient) continue;
    c.candidates.push_back(e.value);
    if (!study.objectives.empty()) {
      mine.push_back(c.front_pool.size());
      c.front_pool.push_back({label, e.x, e.value});
    }
  }
  if (!study.objectives.empty()) {
    rj.pareto_front_size = static_cast<std::int64_t>(FrontOf(problem, c.front_pool, mine).size());
  }
  return rj;
}

// A design evaluated outside the runs (the reference, a verification), with its feasibility
// at the first run's constraint tolerance.
SummaryPoint EvaluatePoint(const Study& study, const StudyProblem& problem, const std::string& label,
                           const std::vector<double>& x, PointValue& v) {
  problem.Evaluate(x, v);
  double violation = 0.0;
  for (std::size_t i = 0; v.status.ok() && i < study.constraints.size(); ++i) {
    violation += std::max(0.0, study.constraints[i].lower - v.constraints[i]) +
                 std::max(0.0, v.constraints[i] - study.constraints[i].upper);
  }
  const double tolerance = study.solvers.front().options.constraint_tolerance;
  const bool feasible = v.status.ok() && violation <= tolerance;
  return MakePoint(study, problem, label, x, v, violation, feasible, tolerance);
}

// The reference design evaluated, and whether (and by what) it is dominated.
SummaryPoint MakeReference(const Study& study, const StudyProblem& problem, const Collected& c, PointValue& v,
                           std::optional<ReferenceDominance>& dominance) {
  const ReferencePoint& ref = *study.reference;
  SummaryPoint rp = EvaluatePoint(study, problem, ref.label, ref.x, v);
  rp.reference = true;
  if (!study.dominance.empty() && v.status.ok()) {
    ReferenceDominance& d = dominance.emplace();
    d.reference = ref.label;
    for (const auto& [m, maximize] : study.dominance) d.metrics.push_back({m.label, maximize});
    for (const PointValue& cand : c.candidates) d.dominating_evaluations += DominatesInMetrics(study, problem, cand, v) ? 1 : 0;
    for (const auto& best : c.feasible_bests) {
      if (DominatesInMetrics(study, problem, best.value, v)) d.dominated_by_reported_points.push_back(best.label);
    }
    d.dominated = d.dominating_evaluations > 0;
    d.feasible_evaluations = static_cast<std::int64_t>(c.candidates.size());
  }
  return rp;
}

// The hypervolume of the front over every run's feasible evaluations, and of each run's own,
// in the objectives' units (minimised), up to one reference point: each objective's worst on
// the whole front, a tenth of its span further out (a tenth of its size, or 0.1, for a front
// of one value).
std::optional<ParetoSummary::Hypervolume> FrontHypervolume(const Study& study, const StudyProblem& problem,
                                                            const Collected& c) {
  const auto minimised = [&](const PointValue& v) {
    std::vector<double> f;
    for (const auto& [m, maximize] : study.objectives) {
      f.push_back((maximize ? -1.0 : 1.0) * FromSi(v.outputs[problem.OutputIndex(m)], m.unit));
    }
    return f;
  };
  const auto front_of = [&](const std::vector<std::size_t>& subset) {
    std::vector<std::vector<double>> f;
    for (std::size_t i : FrontOf(problem, c.front_pool, subset)) f.push_back(minimised(c.front_pool[i].value));
    return f;
  };
  std::vector<std::size_t> all(c.front_pool.size());
  std::iota(all.begin(), all.end(), std::size_t{0});
  const std::vector<std::vector<double>> front = front_of(all);
  if (front.empty()) return std::nullopt;
  ParetoSummary::Hypervolume hv;
  std::vector<double> reference;
  for (std::size_t k = 0; k < study.objectives.size(); ++k) {
    double lo = front[0][k], hi = front[0][k];
    for (const auto& f : front) lo = std::min(lo, f[k]), hi = std::max(hi, f[k]);
    const double margin = hi > lo ? 0.1 * (hi - lo) : (hi != 0 ? 0.1 * std::abs(hi) : 0.1);
    reference.push_back(hi + margin);
    const auto& [m, maximize] = study.objectives[k];
    hv.reference[m.label] = maximize ? -reference.back() : reference.back();
  }
  const std::optional<double> value = Hypervolume(front, reference);
  if (!value) return std::nullopt;
  hv.value = *value;
  // A stretch [a, b) of the first (minimised) objective: each point's first objective raised
  // to a, the reference's lowered to b; what lies beyond b adds nothing.
  double lo = front[0][0], hi = front[0][0];
  for (const auto& f : front) lo = std::min(lo, f[0]), hi = std::max(hi, f[0]);
  const auto stretch = [&](std::vector<std::vector<double>> points, int b) {
    const double a = lo + (hi - lo) * b / ParetoSummary::kFrontStretches;
    std::vector<double> r = reference;
    r[0] = b + 1 == ParetoSummary::kFrontStretches ? reference[0] : lo + (hi - lo) * (b + 1) / ParetoSummary::kFrontStretches;
    for (auto& f : points) f[0] = std::max(f[0], a);
    return Hypervolume(points, r).value_or(NAN);
  };
  std::map<std::string, std::vector<std::size_t>> by_run;
  for (std::size_t i = 0; i < c.front_pool.size(); ++i) by_run[c.front_pool[i].run].push_back(i);
  for (const auto& [run, subset] : by_run) {
    const std::vector<std::vector<double>> own = front_of(subset);
    hv.runs[run] = Hypervolume(own, reference).value_or(NAN);
    for (int b = 0; b < ParetoSummary::kFrontStretches; ++b) hv.stretches[run].push_back(stretch(own, b));
  }
  return hv;
}

// The Pareto front over every run's feasible evaluations, along the first objective.
ParetoSummary MakePareto(const Study& study, const StudyProblem& problem, const Collected& c, const PointValue* reference,
                         std::optional<ReferenceDominance>& dominance) {
  std::vector<std::size_t> all(c.front_pool.size());
  std::iota(all.begin(), all.end(), std::size_t{0});
  const std::vector<std::size_t> front = FrontOf(problem, c.front_pool, all);
  ParetoSummary p;
  p.method = study.pareto.method == ParetoSettings::Method::kWeightedSum ? "weighted_sum" : "epsilon_constraint";
  p.points = study.pareto.points;
  for (const auto& [m, maximize] : study.objectives) p.objectives.push_back({m.label, maximize});
  p.feasible_evaluations = static_cast<std::int64_t>(c.front_pool.size());
  for (std::size_t i : front) {
    const FrontCandidate& fc = c.front_pool[i];
    FrontMember& member = p.front.emplace_back(FrontMember{fc.run, DesignValues(study, fc.x), {}});
    for (const auto& [m, maximize] : study.objectives) {
      member.objectives[m.label] = FromSi(fc.value.outputs[problem.OutputIndex(m)], m.unit);
    }
  }
  p.hypervolume = FrontHypervolume(study, problem, c);
  const std::string first = study.objectives[0].first.label;
  const bool first_max = study.objectives[0].second;
  std::stable_sort(p.front.begin(), p.front.end(), [&](const FrontMember& a, const FrontMember& b) {
    const double va = a.objectives.at(first), vb = b.objectives.at(first);
    return first_max ? va > vb : va < vb;
  });
  if (reference && dominance) {
    // Which members of the front beat the reference in every objective at once.
    const std::vector<double> fr = problem.MinimisedObjectives(*reference);
    auto& by = dominance->dominating_front_points.emplace();
    for (std::size_t i : front) {
      if (Dominates(problem.MinimisedObjectives(c.front_pool[i].value), fr)) {
        by.push_back({c.front_pool[i].run, DesignValues(study, c.front_pool[i].x), {}});
      }
    }
  }
  return p;
}

RunSummary SummaryHeader(const Study& study, int threads, const std::string& started, const std::filesystem::path& dir) {
  RunSummary s;
  s.study = {study.name, study.description, study.file, study.problem->kind, study.seed, threads, kVersion, started,
             dir.string(), {}, false};
  for (const auto& [key, value, whole] : study.swept) s.study.sweep[key] = {value, whole};
  for (const auto& d : study.design) {
    s.design_variables.push_back({d.name, FromSi(d.lower, d.unit), FromSi(d.upper, d.unit), FromSi(d.initial, d.unit)});
  }
  if (study.derived) {
    for (const auto& d : study.derived->derived()) {
      if (!d.by_default) s.derived_parameters.push_back({d.key, d.expression});
    }
  }
  s.objective = {study.objective.label, study.maximize};
  for (const auto& con : study.constraints) {
    s.constraints.push_back({con.metric.label, FromSi(con.lower, con.metric.unit), FromSi(con.upper, con.metric.unit)});
  }
  for (const Metric& m : study.metrics) {
    s.metrics.push_back({m.label, std::string(QuantityName(m.unit.quantity)), std::string(m.unit.suffix)});
  }
  return s;
}

// How many evaluations a run makes (sampling), or its budget (optimisers; 0: none).
std::pair<long long, bool> ExpectedEvaluations(const Study& study, const SolverRun& run) {
  if (run.multistart()) return {run.options.max_evaluations, false};
  if (run.sampler == Sampler::kGrid) {
    long long n = 1;
    for (const auto& d : study.design) n *= static_cast<long long>(GridAxisFor(d, run).size());
    return {n, true};
  }
  if (run.sampler == Sampler::kLhs || run.sampler == Sampler::kSobol) return {run.designs, true};
  if (run.sampler == Sampler::kPoints) return {run.points.rows(), true};
  if (const auto planned = PlannedEvaluations(run.backend, run.options.backend_options, static_cast<int>(study.design.size()))) {
    return {std::min<long long>(*planned, run.options.max_evaluations), true};
  }
  return {run.options.max_evaluations, false};
}

// The files a finished (or stopped) run leaves beside its record: evaluations.csv first, so
// that the summary names it only once it is there; then summary.json, summary.md and the
// report (its page, which reads summary.json). When one cannot be written, summary.json
// says so (exit code 1, as the process ends) before the WriteError goes on.
void WriteOutputs(const std::filesystem::path& dir, RunSummary& summary) {
  const auto write_summary = [&] { WriteAtomically(dir / "summary.json", ToJson(summary).dump(2) + "\n"); };
  const auto say_failed = [&] {
    summary.exit_code = kExitInternal;
    try {
      write_summary();
    } catch (const WriteError&) {  // the disk is full: the first error is the one to report
    }
  };
  if (summary.record && summary.record->csv) {
    try {
      WriteRecordFile(dir, "history", RecordFormat::kCsv, dir / *summary.record->csv);
    } catch (const WriteError&) {
      summary.record->csv.reset();
      say_failed();
      throw;
    }
  }
  try {
    write_summary();
    WriteAtomically(dir / "summary.md", SummaryMarkdown(summary));
    WriteReport({dir}, dir / "report.html", false);
  } catch (const WriteError&) {
    say_failed();
    throw;
  }
}

// The run itself, in its folder; `recorded`: the evaluations the record got, also when a
// WriteError ends the run.
StudyOutcome RunInFolder(Study& study, const RunOptions& options, const std::filesystem::path& dir, int threads,
                         int& recorded) {
  StudyOutcome outcome;
  outcome.results_dir = dir;
  const std::string started = UtcNow("%Y-%m-%dT%H:%M:%SZ");
  const std::filesystem::path resolved_file = dir / "study.resolved.toml";
  std::string resolved_text;
  if (options.resume) {
    // Kept as the run wrote it: the record checks that it is unchanged.
    std::ifstream in(resolved_file, std::ios::binary);
    resolved_text.assign(std::istreambuf_iterator<char>(in), {});
  } else {
    RunSection& run = study.resolved.run.emplace();
    run.rehabopt_version = Written<std::string>{kVersion, {}};
    run.started_utc = Written<std::string>{started, {}};
    run.threads = Written<std::int64_t>{threads, {}};
    run.host = Written<std::string>{HostName(), {}};
    run.hardware_threads = Written<std::int64_t>{static_cast<std::int64_t>(std::thread::hardware_concurrency()), {}};
    for (const auto& [key, value, whole] : study.swept) {
      run.sweep.push_back({key, {}, whole ? SpecValue::Integer(static_cast<std::int64_t>(value[0]))
                                          : SpecValue::Numbers(value, value.size() != 1)});
    }
    std::ostringstream os;
    os << "# Resolved by rehabopt " << kVersion << " from " << study.file
       << ": every default filled in; [run] says where and how it ran.\n"
       << SpecText(study.resolved) << '\n';
    resolved_text = os.str();
    WriteAtomically(resolved_file, resolved_text);
  }

  std::optional<EvaluationRecord> record;  // an analysis study evaluates no designs
  if (!study.solvers.empty()) record.emplace(outcome.results_dir, study, resolved_text, options.resume);
  if (options.ranks) options.ranks->Announce(resolved_file, EvaluationSettingsKey(study));
  struct CountOnExit {
    const std::optional<EvaluationRecord>& record;
    int& count;
    ~CountOnExit() { count = record ? record->computed() : 0; }
  } count_on_exit{record, recorded};
  const StudyProblem problem(study, record ? &*record : nullptr, options.ranks);

  Collected collected;
  std::vector<SummaryRun> runs;
  std::vector<SummaryPoint> points;
  bool interrupted = false;
  for (std::size_t k = 0; k < study.solvers.size() && !interrupted; ++k) {
    const SolverRun& run = study.solvers[k];
    // Optimisers sweep the front of a multi-objective study; sampling back-ends just sample.
    // Multi-objective back-ends (pagmo:nsga2, ...) search the front themselves.
    const bool sweep = !study.objectives.empty() && !IsSamplingBackend(run.backend) &&
                       !(!run.multistart() && BackendCapabilities(run.backend).multi_objective);
    // Under mpirun, a multi-start's starts go to the ranks (not a sweep's: its problems are
    // the front's, which the other ranks do not build).
    const std::unique_ptr<StartRunner> starts =
        options.ranks && run.multistart() && !sweep
            ? options.ranks->Starts(static_cast<int>(k), *record, problem)
            : nullptr;
    const std::unique_ptr<Solver> solver = MakeRunSolver(study, problem, run, starts.get());
    const std::string label =  // "grid", "nlopt:LN_COBYLA", "multistart:ipopt", "weighted_sum:ipopt", ...
        (sweep ? std::string(study.pareto.method == ParetoSettings::Method::kWeightedSum ? "weighted_sum:"
                                                                                         : "epsilon_constraint:")
               : std::string()) +
        solver->name();
    const auto [total, exact] = ExpectedEvaluations(study, run);
    // Counted as evaluations finish (computed or served by the record), on any thread.
    const long long before = record->computed() + record->served();
    const Progress progress(options.progress, label, total, exact && !sweep,
                            [&record, before] { return record->computed() + record->served() - before; });
    record->BeginRun(static_cast<int>(k));
    const EvaluationObserver write = [&](const Evaluation& e) { record->Append(static_cast<int>(k), label, e, problem); };
    const SolveResult r = sweep ? ParetoSweep(study, problem, run.options,
                                              [&] { return MakeRunSolver(study, problem, run); }, write)
                                : solver->Solve(problem, run.options, write);
    record->Flush();
    runs.push_back(MakeRun(study, problem, run, label, r, collected));
    if (runs.back().best) points.push_back(*runs.back().best);
    interrupted = r.termination == Termination::kInterrupted;
  }

  // A multi-objective study's front polished: spread members refined by epsilon-constraint
  // solves (engine/pareto.hpp), recorded as one more run after the study's own.
  if (!study.objectives.empty() && study.pareto.polish_points > 0 && !interrupted) {
    const auto members = PolishMembers(problem, collected.front_pool, study.pareto.polish_points);
    if (!members.empty()) {
      SolverRun polish;
      polish.backend = study.pareto.polish_backend;
      polish.options = study.solvers.front().options;
      polish.options.max_evaluations = study.pareto.polish_evaluations;
      polish.options.backend_options.clear();
      polish.options.on_failure = SolverOptions::OnFailure::kAbort;  // ends that member's solve only
      const int k = static_cast<int>(study.solvers.size());
      const std::string label = "polish:" + polish.backend;
      const long long before = record->computed() + record->served();
      const Progress progress(options.progress, label, static_cast<long long>(members.size()) * polish.options.max_evaluations,
                              false, [&record, before] { return record->computed() + record->served() - before; });
      record->BeginRun(k);
      const EvaluationObserver write = [&](const Evaluation& e) { record->Append(k, label, e, problem); };
      const SolveResult r = PolishFront(study, problem, polish.options, [&] { return MakeSolver(polish.backend); },
                                        members, write);
      record->Flush();
      runs.push_back(MakeRun(study, problem, polish, label, r, collected));
      if (runs.back().best) points.push_back(*runs.back().best);
      interrupted = r.termination == Termination::kInterrupted;
    }
  }

  RunSummary summary = SummaryHeader(study, threads, started, outcome.results_dir);
  summary.study.resumed = options.resume;
  summary.runs = std::move(runs);
  if (record) {
    record->Flush();
    const std::int64_t rows = HistoryRows(outcome.results_dir);
    summary.record = SummaryRecord{EvaluationRecord::kFileName, record->computed(), record->served(), rows,
                                   rows <= kMaxCsvRows ? std::optional<std::string>("evaluations.csv") : std::nullopt};
  }
  std::optional<PointValue> reference_value;
  std::optional<ReferenceDominance> dominance;
  if (study.reference && !interrupted) {
    PointValue v;
    points.push_back(MakeReference(study, problem, collected, v, dominance));
    if (v.status.ok()) reference_value = v;
  }
  if (study.verification && !interrupted) {
    // Each run's best feasible design and the reference again, on other and more samples.
    const Study check = VerificationStudy(study);
    const StudyProblem check_problem(check, nullptr, options.ranks, SharedProblem::kVerification);
    const std::string suffix = " at " + std::to_string(study.verification->samples_factor) + "x samples";
    auto verify = [&](const std::string& label, const std::vector<double>& x, bool reference) {
      PointValue v;
      SummaryPoint p = EvaluatePoint(check, check_problem, label + suffix, x, v);
      p.reference = reference;
      p.samples_factor = study.verification->samples_factor;
      points.push_back(std::move(p));
    };
    for (const auto& best : collected.feasible_bests) verify(best.label, best.x, false);
    if (study.reference) verify(study.reference->label, study.reference->x, true);
  }
  summary.points = std::move(points);
  if (!study.objectives.empty()) {
    summary.pareto = MakePareto(study, problem, collected, reference_value ? &*reference_value : nullptr, dominance);
  }
  summary.reference_dominance = dominance;
  bool analysis_failed = false;
  if (!interrupted) {
    std::vector<AnalysedDesign> at;  // the fixed robot, or the reference and each run's best feasible design
    if (study.design.empty()) {
      at.push_back({"fixed parameters", {}});
    } else {
      if (study.reference) at.push_back({study.reference->label, study.reference->x});
      for (const auto& best : collected.feasible_bests) at.push_back({best.label, best.x});
    }
    summary.analyses = RunAnalyses(study, outcome.results_dir, at, analysis_failed);
  }
  // A Ctrl-C during the analyses (or between runs) ends the run as interrupted too.
  interrupted = interrupted || InterruptRequested();
  summary.interrupted = interrupted;

  const bool failed = collected.any_failure || analysis_failed;
  outcome.exit_code = interrupted ? InterruptedExitCode()
                      : failed    ? kExitSolverFailed
                                  : (collected.any_feasible || study.solvers.empty() ? kExitOk : kExitNoFeasible);
  summary.exit_code = outcome.exit_code;
  WriteOutputs(outcome.results_dir, summary);
  outcome.summary = std::move(summary);
  return outcome;
}

}  // namespace

int InterruptedExitCode() { return 128 + (InterruptSignal() > 0 ? InterruptSignal() : SIGINT); }
bool IsInterruptedExit(int code) {
  return code == 128 + SIGINT || code == 128 + SIGTERM || code == 128 + SIGHUP;
}

int HardwareCores() { return static_cast<int>(std::max(1u, std::thread::hardware_concurrency())); }

void ServeStudyEvaluations(MpiRanks& ranks, int threads) {
  const tbb::global_control parallelism(tbb::global_control::max_allowed_parallelism, threads);
  struct Loaded {
    Study study, check;
    std::unique_ptr<StudyProblem> problem, check_problem;
  };
  ServeEvaluations(ranks, [](const std::filesystem::path& resolved, const std::string& key) {
    auto loaded = std::make_shared<Loaded>();
    loaded->study = LoadStudy(resolved);
    if (EvaluationSettingsKey(loaded->study) != key) {
      throw RecordError(resolved.string() + ": read on this rank, it does not give rank 0's evaluations (another "
                                            "version of rehabopt, or files that differ between hosts)");
    }
    loaded->problem = std::make_unique<StudyProblem>(loaded->study);
    RankStudy out;
    out.problems = {{loaded, loaded->problem.get()}, nullptr};
    if (loaded->study.verification) {
      loaded->check = VerificationStudy(loaded->study);
      loaded->check_problem = std::make_unique<StudyProblem>(loaded->check);
      out.problems[static_cast<int>(SharedProblem::kVerification)] = {loaded, loaded->check_problem.get()};
    }
    out.solve_start = [loaded](int run, int start, EvaluationStore& store) {
      const Study& study = loaded->study;
      if (run < 0 || static_cast<std::size_t>(run) >= study.solvers.size() || !study.solvers[run].multistart()) {
        throw InvalidProblemError("rank 0 handed out a start of run " + std::to_string(run) +
                                  ", which is not a multi-start run of this study");
      }
      const StudyProblem problem(study, &store);
      return MakeMultiStart(study, problem, study.solvers[run])->SolveStart(problem, study.solvers[run].options, start);
    };
    return out;
  });
}

StudyOutcome RunStudy(Study study, const RunOptions& options) {
  if (options.seed && options.resume && *options.seed != study.seed) {
    throw RecordError("--seed " + std::to_string(*options.seed) + " contradicts the seed of the run being resumed (" +
                      std::to_string(study.seed) + ", in its study.resolved.toml): a resumed run keeps its seed; "
                      "leave --seed out");
  }
  if (options.seed) {
    study.seed = *options.seed;
    for (SolverRun& r : study.solvers) r.options.seed = *options.seed;
    if (study.resolved.study) study.resolved.study->seed->value = static_cast<std::int64_t>(*options.seed);
  }
  // A resume keeps the run's threads unless told otherwise (results do not depend on them).
  int threads = options.threads > 0 ? options.threads : HardwareCores();
  if (options.resume && options.threads == 0) {
    const auto& recorded = study.resolved.run ? study.resolved.run->threads : std::nullopt;
    if (recorded && recorded->value >= 1 && recorded->value <= kMaxThreads) threads = static_cast<int>(recorded->value);
  }
  tbb::global_control parallelism(tbb::global_control::max_allowed_parallelism, threads);

  std::optional<FolderLock> lock;
  bool created = false;
  const std::filesystem::path dir = RunDirectory(study, options, lock, created);
  int recorded = 0;
  try {
    return RunInFolder(study, options, dir, threads, recorded);
  } catch (const WriteError& e) {
    if (recorded > 0 || options.resume) {
      throw WriteError(std::string(e.what()) + "\nevery finished evaluation is in the record: once the cause is fixed, "
                                               "continue with\n  rehabopt run --resume " + dir.string());
    }
    std::string note = "\nnothing was recorded";
    if (created) {
      lock.reset();
      std::error_code ec;
      std::filesystem::remove_all(dir, ec);
      if (!ec) note += "; the results folder " + dir.string() + " was removed";
    }
    throw WriteError(std::string(e.what()) + note);
  }
}

}  // namespace rehabopt
