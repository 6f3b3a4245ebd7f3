#include "engine/study_builder.hpp"

#include <fstream>
#include <sstream>

#include "engine/csv_table.hpp"
#include "solvers/registry.hpp"
#include "solvers/sampling.hpp"

namespace rehabopt::study_loading {

const SolverNumberKey* FindSolverNumber(const std::string& name) {
  for (const SolverNumberKey& k : kSolverNumberKeys) {
    if (name == k.name) return &k;
  }
  return nullptr;
}

std::optional<double> SolverNumber(const SolverSection& s, const SolverNumberKey& key) {
  if (key.real) return s.*key.real ? std::optional((s.*key.real)->value) : std::nullopt;
  const auto& whole = key.whole == &SolverSection::designs && !s.designs ? s.samples : s.*key.whole;
  return whole ? std::optional(static_cast<double>(whole->value)) : std::nullopt;
}

void SetSolverNumber(SolverSection& s, const SolverNumberKey& key, double value) {
  if (key.real) {
    s.*key.real = Written<double>{value, {}};
  } else {
    s.*key.whole = Written<std::int64_t>{static_cast<std::int64_t>(value), {}};
  }
}

namespace {
template <typename T>
T Or(const std::optional<Written<T>>& field, T fallback) {
  return field ? field->value : fallback;
}
// A value rehabopt fills in stays where the file wrote it, if it did.
template <typename T>
std::optional<Written<T>> Filled(const std::optional<Written<T>>& field, T value) {
  return Written<T>{value, field ? field->at : Where{}};
}
}  // namespace

void StudyBuilder::ReadSolvers() {
  const auto& tables = spec_.solver.items;
  if (tables.empty()) r_.Error(spec_.at, "missing [solver] (or [[solver]] tables): which back-end runs the study?");
  for (std::size_t k = 0; k < tables.size(); ++k) {
    const SolverSection& t = tables[k];
    const std::string what = tables.size() == 1 ? "[solver]" : "[[solver]] #" + std::to_string(k + 1);
    SolverRun run;
    if (!t.backend) continue;
    run.backend = t.backend->value;
    SolverOptions& o = run.options;
    o.xtol_rel = Or(t.xtol_rel, o.xtol_rel);
    o.ftol_rel = Or(t.ftol_rel, o.ftol_rel);
    o.ftol_abs = Or(t.ftol_abs, o.ftol_abs);
    // A count in [lo, hi], or `fallback` (when not given, or out of range: said by the Reader).
    auto count = [&](const std::optional<Written<std::int64_t>>& field, const char* key, std::int64_t lo,
                     std::int64_t hi, int fallback) {
      if (!field) return fallback;
      SpecValue v = SpecValue::Integer(field->value);
      v.at = field->at;
      const auto n = r_.Integer(v, key, what, lo, hi);
      return n ? static_cast<int>(*n) : fallback;
    };
    o.max_evaluations = count(t.max_evaluations, "max_evaluations", 0, StudyLimits::kEvaluations, o.max_evaluations);
    o.max_time_seconds = Or(t.max_time_s, o.max_time_seconds);
    o.constraint_tolerance = Or(t.constraint_tolerance, o.constraint_tolerance);
    if (t.finite_difference) {
      if (t.finite_difference->value == "forward") {
        o.finite_difference = SolverOptions::FiniteDifference::kForward;
      } else if (t.finite_difference->value != "central") {
        r_.Error(t.finite_difference->at, what + ": finite_difference must be \"forward\" or \"central\", got \"" +
                                              t.finite_difference->value + "\"");
      }
    }
    if (t.on_evaluation_failure) {
      const std::string& policy = t.on_evaluation_failure->value;
      if (policy == "skip") {
        o.on_failure = SolverOptions::OnFailure::kSkip;
      } else if (policy == "penalty") {
        o.on_failure = SolverOptions::OnFailure::kPenalty;
      } else if (policy != "abort") {
        r_.Error(t.on_evaluation_failure->at,
                 what + ": on_evaluation_failure must be \"abort\", \"skip\" or \"penalty\", got \"" + policy + "\"");
      }
    }
    // In the objective's unit, like the objective: a value worse than any real one.
    if (t.failure_penalty) {
      if (o.on_failure != SolverOptions::OnFailure::kPenalty) {
        r_.Error(t.failure_penalty->at, what + ": failure_penalty needs on_evaluation_failure = \"penalty\"");
      }
      o.failure_penalty = t.failure_penalty->value * (s_.objective.label.empty() ? 1.0 : s_.objective.unit.to_si);
    } else if (o.on_failure == SolverOptions::OnFailure::kPenalty) {
      r_.Error(t.on_evaluation_failure->at,
               what + ": on_evaluation_failure = \"penalty\" needs failure_penalty (the objective value a failed "
                      "evaluation counts as, in the objective's unit)");
    }
    o.evaluation_retries = count(t.evaluation_retries, "evaluation_retries", 0, StudyLimits::kRetries, 0);
    for (const SpecEntry& e : t.options) {
      if (e.value.type == SpecValue::Type::kInteger) {
        o.backend_options[e.key] = e.value.integer;
      } else if (e.value.type == SpecValue::Type::kFloat) {
        o.backend_options[e.key] = e.value.number;
      } else {
        o.backend_options[e.key] = e.value.text;
      }
    }
    run.grid_points = count(t.grid_points, "grid_points", 2, StudyLimits::kEvaluations, run.grid_points);
    run.designs = t.designs ? count(t.designs, "designs", 1, StudyLimits::kEvaluations, run.designs)
                            : count(t.samples, "samples", 1, StudyLimits::kEvaluations, run.designs);
    run.scramble = Or(t.scramble, run.scramble);
    run.local = Or<std::string>(t.local, "");
    run.starts = Or(t.starts, run.starts);
    run.sampler = SamplerNamed(run.multistart() ? run.starts : run.backend);
    run.merge_tolerance = Or(t.merge_tolerance, run.merge_tolerance);
    std::optional<std::filesystem::path> points_path;
    if (t.points_file) {
      if (auto input = ReadInputFile(t.points_file->value, "points_file", t.points_file->at, StudyLimits::kPointsFileBytes)) {
        ReadPoints(*input, t.points_file->at, run);
        points_path = input->path;
      }
    }
    o.seed = s_.seed;
    std::string why;
    if (!o.IsValid(&why)) r_.Error(t.at, what + ": " + why);
    CheckBackend(run, t, what);
    // A back-end whose own options say how many evaluations it makes (pagmo's population
    // and generations) has that budget unless max_evaluations says otherwise.
    if (const auto planned = PlannedEvaluations(run.backend, o.backend_options, static_cast<int>(s_.design.size()))) {
      if (*planned > StudyLimits::kEvaluations) {
        r_.Error(t.options_table ? t.options_table->at : t.at,
                 what + ": population and generations make " + std::to_string(*planned) +
                     " evaluations, more than the limit of " + std::to_string(StudyLimits::kEvaluations));
      } else if (!t.max_evaluations) {
        o.max_evaluations = static_cast<int>(*planned);
      }
    }
    // "No limit" is the largest budget: what a run keeps in memory stays bounded.
    if (o.max_evaluations == 0) o.max_evaluations = static_cast<int>(StudyLimits::kEvaluations);
    SolverSection& rt = Resolved().solver.items[k];
    rt.xtol_rel = Filled(t.xtol_rel, o.xtol_rel);
    rt.ftol_rel = Filled(t.ftol_rel, o.ftol_rel);
    rt.ftol_abs = Filled(t.ftol_abs, o.ftol_abs);
    rt.max_evaluations = Filled<std::int64_t>(t.max_evaluations, o.max_evaluations);
    rt.max_time_s = Filled(t.max_time_s, o.max_time_seconds);
    rt.constraint_tolerance = Filled(t.constraint_tolerance, o.constraint_tolerance);
    rt.on_evaluation_failure = Filled<std::string>(t.on_evaluation_failure,
                                                   o.on_failure == SolverOptions::OnFailure::kSkip      ? "skip"
                                                   : o.on_failure == SolverOptions::OnFailure::kPenalty ? "penalty"
                                                                                                        : "abort");
    rt.evaluation_retries = Filled<std::int64_t>(t.evaluation_retries, o.evaluation_retries);
    rt.finite_difference = Filled<std::string>(
        t.finite_difference, o.finite_difference == SolverOptions::FiniteDifference::kForward ? "forward" : "central");
    // Absolute in the resolved study, which is read from the results folder on resume.
    if (points_path) rt.points_file = Filled(t.points_file, points_path->string());
    if (run.sampler == Sampler::kGrid) rt.grid_points = Filled<std::int64_t>(t.grid_points, run.grid_points);
    rt.samples.reset();  // written under its name, designs
    if (run.sampler == Sampler::kLhs || run.sampler == Sampler::kSobol || run.multistart()) {
      rt.designs = Filled<std::int64_t>(t.designs ? t.designs : t.samples, run.designs);
    }
    if (run.sampler == Sampler::kSobol) rt.scramble = Filled(t.scramble, run.scramble);
    if (run.multistart()) {
      rt.starts = Filled(t.starts, run.starts);
      rt.merge_tolerance = Filled(t.merge_tolerance, run.merge_tolerance);
    }
    s_.solvers.push_back(run);
  }
}

std::optional<StudyBuilder::InputText> StudyBuilder::ReadInputFile(const std::string& file, const std::string& key,
                                                                   const Where& at, std::uintmax_t max_bytes) {
  if (file.empty()) {
    r_.Error(at, key + " must name a file (relative to the study file), got \"\"");
    return std::nullopt;
  }
  std::filesystem::path path = std::filesystem::path(s_.file).parent_path() / file;
  std::string why;
  std::optional<std::string> text = ReadBoundedFile(path, max_bytes, why);
  if (!text) {
    r_.Error(at, key + " '" + file + "': " + why);
    return std::nullopt;
  }
  std::error_code ec;
  path = std::filesystem::absolute(path, ec).lexically_normal();
  if (ec) {
    r_.Error(at, key + " '" + file + "': " + ec.message());
    return std::nullopt;
  }
  s_.inputs.push_back({path.string(), ContentFingerprint(*text)});
  return InputText{path, std::move(*text)};
}

void StudyBuilder::ReadPoints(const InputText& input, const Where& at, SolverRun& run) {
  try {
    run.points = ParsePointsCsv(input.text, s_.design, input.path.string());
  } catch (const std::invalid_argument& e) {
    r_.Error(at, e.what());
  }
}

ProblemShape StudyBuilder::ShapeFromFile() const {
  ProblemShape shape;
  shape.least_squares = !spec_.residual.items.empty();
  shape.objectives = std::max<int>(1, static_cast<int>(spec_.objective.items.size()));
  for (const ConstraintSection& c : spec_.constraint.items) {
    ++(c.lower && c.upper && c.lower->value == c.upper->value ? shape.equality_constraints
                                                              : shape.inequality_constraints);
  }
  return shape;
}

void StudyBuilder::CheckBackend(const SolverRun& run, const SolverSection& t, const std::string& what) {
  const Where& at = t.backend->at;
  const bool multistart = run.multistart();
  if (multistart) {
    if (run.local.empty() || IsSamplingBackend(run.local) || run.local == kMultiStart) {
      r_.Error(at, what + ": multistart needs local = \"<back-end>\", an optimiser such as \"nlopt:LN_COBYLA\" or \"ipopt\"");
      return;
    }
    if (run.local.starts_with("pagmo:")) {
      r_.Error(t.local ? t.local->at : at, what + ": local = \"" + run.local + "\": a pagmo algorithm starts from a "
                                           "random population, not from a start point; run it as a back-end of its own");
      return;
    }
    if (!run.sampler) {
      r_.Error(t.starts ? t.starts->at : at,
               what + ": starts must be \"grid\", \"lhs\", \"sobol\" or \"points\", got \"" + run.starts + "\"");
      return;
    }
  }
  if (run.sampler == Sampler::kPoints && !t.points_file) {
    r_.Error(at, what + ": \"points\" needs points_file = \"<file>.csv\"");
  }
  if (!(run.merge_tolerance >= 0)) r_.Error(at, what + ": merge_tolerance must be >= 0");
  SolverCapabilities caps;
  try {
    caps = BackendCapabilities(multistart ? run.local : run.backend);
  } catch (const BackendUnavailableError& e) {
    r_.Error(at, e.what(), /*unavailable=*/true);
    return;
  } catch (const std::exception& e) {
    r_.Error(at, e.what());
    return;
  }
  if (const std::string why = CheckBackendOptions(multistart ? run.local : run.backend, run.options.backend_options);
      !why.empty()) {
    r_.Error(t.options_table ? t.options_table->at : at, what + ": " + why);
  }
  // The one capability check (solvers/), on the constraints as the file states them, so
  // that a constraint with an error of its own still counts.
  for (const std::string& why : ExplainUnsupported(caps, ShapeFromFile(), run.options)) {
    const bool failures = why.find("on_evaluation_failure") != std::string::npos;
    r_.Error(failures && t.on_evaluation_failure ? t.on_evaluation_failure->at : at,
             what + ": back-end '" + (multistart ? run.local : run.backend) + "' " + why);
  }
  // What the sampler (or the multi-start) makes must fit the budget, checked here as the
  // run would refuse it.
  const long long budget = run.options.max_evaluations > 0 ? run.options.max_evaluations : StudyLimits::kEvaluations;
  const std::string budget_text = run.options.max_evaluations > 0
                                      ? "max_evaluations = " + std::to_string(run.options.max_evaluations)
                                      : "the limit of " + std::to_string(StudyLimits::kEvaluations) + " evaluations";
  if (run.sampler == Sampler::kGrid) {
    double nodes = 1;  // counted without making the axes, in floating point: no overflow
    try {
      for (const auto& d : s_.design) {
        if (d.upper > d.lower) {
          nodes *= GridAxisSize(d.lower, d.upper, d.grid_step.value_or((d.upper - d.lower) / (run.grid_points - 1)));
        }
      }
    } catch (const std::exception& e) {
      r_.Error(at, what + ": " + e.what());
      return;
    }
    if (nodes > static_cast<double>(budget)) {
      r_.Error(at, what + ": the grid has " + Num(nodes) + " nodes, more than " + budget_text +
                       "; raise max_evaluations or coarsen grid_step");
    }
  }
  const long long points = run.sampler == Sampler::kPoints                                     ? run.points.rows()
                           : run.sampler == Sampler::kLhs || run.sampler == Sampler::kSobol ? run.designs
                                                                                              : 0;
  if (points > budget) {
    r_.Error(at, what + ": " + std::to_string(points) + (multistart ? " starts" : " points") + " are more than " +
                     budget_text + (multistart ? " (each start needs at least one evaluation)" : ""));
  }
}

}  // namespace rehabopt::study_loading
