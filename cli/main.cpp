// rehabopt: run, check and list design studies. Exit codes are fixed (engine/run.hpp,
// README "Exit codes"): errors of the user are 2/3, outcomes 4/5, our own bugs 1.
#include <CLI/CLI.hpp>

#include <csignal>
#include <optional>
#include <fstream>
#include <iostream>
#include <sstream>
#include <sys/prctl.h>
#include <unistd.h>

#include "cli/app.hpp"
#include "engine/batch.hpp"
#include "engine/evaluation_ranks.hpp"
#include "engine/mpi_ranks.hpp"
#include "engine/record.hpp"
#include "engine/report.hpp"
#include "engine/run.hpp"
#include "engine/study.hpp"
#include "solvers/registry.hpp"

namespace {
using namespace rehabopt;

int ReportStudyError(const StudyError& e) {
  for (const auto& issue : e.issues()) std::cerr << "error: " << issue << '\n';
  std::cerr << e.issues().size() << (e.issues().size() == 1 ? " error" : " errors") << " in the study file\n";
  return e.only_unavailable_backends() ? kExitUnavailable : kExitBadInput;
}

// What a study file says in an outdated way (it still runs).
void PrintWarnings(const Study& s) {
  for (const auto& w : s.warnings) std::cerr << "warning: " << w << '\n';
}

std::string Spelled(const std::string& base, Quantity q) { return AcceptedSpellings(base, q); }

// A number in a unit, as a study would write it.
std::string InUnit(double si, const Unit& u) {
  std::ostringstream os;
  os.precision(12);
  os << si / u.to_si;
  return os.str();
}

void ListSettings(const std::vector<SettingSpec>& settings) {
  for (const auto& s : settings) {
    std::cout << "    setting " << Spelled(s.name, s.quantity) << "  " << s.description << "\n            "
              << SettingSummary(s) << (s.requirement ? "; a requirement ([requirements] may state it)" : "")
              << (s.formerly.empty() ? "" : "; formerly " + s.formerly) << '\n';
  }
}

void List() {
  std::cout << "problems:\n";
  for (const ProblemKind& kind : ProblemRegistry()) {
    std::cout << "  " << kind.kind << "\n    " << kind.description << '\n';
    for (const ShapeKey& k : kind.shape_keys) {
      std::cout << "    " << k.name << " = " << k.lower << " to " << k.upper << "  " << k.description << " (required)\n";
    }
    const Shape smallest = kind.SmallestShape();
    std::string at;
    for (const auto& [name, value] : smallest) at.append(at.empty() ? " (for " : ", ").append(name).append(" = ").append(std::to_string(value));
    std::cout << "    parameters" << (at.empty() ? "" : at + ")") << ":\n";
    const auto problem = kind.MakeProblem(smallest);
    for (const auto& par : problem->parameters) {
      const Unit u = DisplayUnit(par.quantity);
      std::cout << "      " << Spelled(par.name, par.quantity) << "  " << par.description << "\n          physical range ["
                << InUnit(par.lower, u) << ", " << InUnit(par.upper, u) << "]"
                << (u.suffix.empty() ? "" : " " + std::string(u.suffix));
      if (par.default_value) std::cout << ", default " << InUnit(*par.default_value, u);
      if (!par.default_from.empty()) std::cout << ", default: " << WithUnit(par.default_from, u) << "'s value";
      std::cout << '\n';
    }
  }
  std::cout << "evaluators:\n";
  for (const EvaluatorSpec& e : EvaluatorRegistry()) {
    std::cout << "  " << e.name << "  (problem " << KindsText(e.problem_kinds) << ")\n    " << e.description << '\n';
    ListSettings(e.settings);
    const auto instance = e.Make(e.Defaults());
    std::cout << "    thread safety: " << ThreadSafetyName(instance->thread_safety()) << '\n';
    for (const auto& o : instance->outputs()) {
      std::cout << "    output  " << Spelled(o.name, o.quantity) << "  " << o.description << '\n';
    }
  }
  std::cout << "analyses:\n";
  for (const AnalysisSpec& a : AnalysisRegistry()) {
    std::cout << "  " << a.name << "  (problem " << KindsText(a.problem_kinds) << ")\n    " << a.description << '\n';
    ListSettings(a.settings);
  }
  std::cout << "solver back-ends:\n";
  for (const BackendInfo& b : ListBackends()) {
    std::cout << "  " << b.name << "  " << b.description;
    if (!b.available) std::cout << "  [unavailable: " << b.how_to_enable << "]";
    std::cout << '\n';
    for (const std::string& o : b.options) std::cout << "    option  " << o << '\n';
  }
}
// `rehabopt check FILE...`: each file's errors, all at once; the exit code is the most
// serious of the files' (2 over 3 over 0).
int Check(const std::vector<std::string>& files, bool resolved) {
  int code = kExitOk;
  for (const std::string& file : files) {
    try {
      const std::vector<Study> studies = LoadStudies(file);
      PrintWarnings(studies.front());
      if (resolved) {
        for (const Study& s : studies) std::cout << "# " << file << ": study " << s.name << "\n" << SpecText(s.resolved) << "\n\n";
        continue;
      }
      const Study& s = studies.front();
      std::cout << file << ": ok (" << s.problem->kind << ", " << s.design.size() << " design variables, "
                << s.constraints.size() << " constraints, " << s.solvers.size() << " solver runs";
      if (studies.size() > 1) std::cout << "; a sweep of " << studies.size() << " studies";
      std::cout << ")\n";
    } catch (const StudyError& e) {
      const int c = ReportStudyError(e);
      code = code == kExitBadInput || c == kExitBadInput ? kExitBadInput : std::max(code, c);
    }
  }
  return code;
}

// The first Ctrl-C (or SIGTERM from a scheduler, or SIGHUP from a closed terminal) asks the
// solvers to stop after their current evaluations, so that everything is recorded, and the
// run ends with 128 + that signal; a second one ends the process at once.
constexpr int kStopSignals[] = {SIGINT, SIGTERM, SIGHUP};

extern "C" void OnInterrupt(int signal) {
  RequestInterrupt(signal);
  static const char note[] = "\nrehabopt: stopping after the current evaluations (Ctrl-C again to abort)\n";
  [[maybe_unused]] const auto n = write(STDERR_FILENO, note, sizeof note - 1);
  struct sigaction dfl {};
  dfl.sa_handler = SIG_DFL;
  for (const int s : kStopSignals) sigaction(s, &dfl, nullptr);
}

void InstallInterruptHandler() {
  struct sigaction sa {};
  sa.sa_handler = OnInterrupt;
  sigemptyset(&sa.sa_mask);
  for (const int s : kStopSignals) sigaction(s, &sa, nullptr);
}

// A run that `batch` started stops as if interrupted when the batch process ends (killed
// with it, or its MPI rank lost): SIGHUP, whose handler never escalates to an abort.
extern "C" void OnParentGone(int signal) { RequestInterrupt(signal); }

void StopWithParent(int parent) {
  struct sigaction sa {};
  sa.sa_handler = OnParentGone;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGHUP, &sa, nullptr);
  prctl(PR_SET_PDEATHSIG, SIGHUP);
  if (getppid() != parent) RequestInterrupt();  // gone before the line above
}

// MPI for a batch started by mpirun; none for a local batch. The options that only mean
// something under mpirun are refused without it, and a build without MPI says how to get it.
std::optional<MpiRanks> StartBatchRanks(const CommandLine& cl) {
  const int launched = LaunchedRanks();
  if (launched == 0) {
    if (cl.jobs_per_rank->count() > 0) {
      throw CLI::ValidationError("--jobs-per-rank", MpiBuiltIn() ? "is for a batch under mpirun (mpirun -n N rehabopt "
                                                                   "batch ...); a local batch takes --jobs"
                                                                 : HowToEnableMpi());
    }
    return std::nullopt;
  }
  if (!MpiBuiltIn()) throw MpiUnavailableError("started by mpirun, but " + std::string(HowToEnableMpi()));
  if (cl.batch_options.jobs > 0) {
    throw CLI::ValidationError("--jobs", "under mpirun, give the studies at once per rank: --jobs-per-rank");
  }
  return std::optional<MpiRanks>(std::in_place);
}

// The newest results folder of a study (folder names are UTC time stamps).
std::filesystem::path LatestRun(const std::filesystem::path& output_dir, const std::string& study) {
  std::filesystem::path latest;
  const std::filesystem::path parent = output_dir / study;
  if (std::filesystem::is_directory(parent)) {
    for (const auto& entry : std::filesystem::directory_iterator(parent)) {
      if (entry.is_directory() && (latest.empty() || entry.path().filename() > latest.filename())) latest = entry.path();
    }
  }
  if (latest.empty()) throw RecordError("no results of study '" + study + "' under " + parent.string() + " to resume");
  return latest;
}

// The study of STUDY that `run` runs: the file's, or its [sweep] point --sweep-point.
Study StudyToRun(const CommandLine& cl) {
  std::vector<Study> studies = LoadStudies(cl.study_path);
  if (cl.sweep_point >= static_cast<int>(studies.size())) {
    throw CLI::ValidationError("--sweep-point", std::to_string(cl.sweep_point) + " is not a point of " + cl.study_path +
                                                    ", which makes " + std::to_string(studies.size()) + " studies");
  }
  if (cl.sweep_point < 0 && studies.size() > 1) {
    throw StudyError({cl.study_path + ": its [sweep] makes " + std::to_string(studies.size()) +
                      " studies; run them with `rehabopt batch " + cl.study_path +
                      "`, or one with --sweep-point K (0 to " + std::to_string(studies.size() - 1) + ")"});
  }
  return std::move(studies[cl.sweep_point < 0 ? 0 : cl.sweep_point]);
}

Progress::Mode ProgressMode(const std::string& name) {
  if (name == "bar") return Progress::Mode::kTerminal;
  if (name == "lines") return Progress::Mode::kLines;
  if (name == "off") return Progress::Mode::kOff;
  return Progress::ForStderr();
}
}  // namespace

int main(int argc, char** argv) {
  // A file-size limit (ulimit -f) makes writes fail with EFBIG, reported like a full disk,
  // instead of killing the process.
  signal(SIGXFSZ, SIG_IGN);
  CommandLine cl;
  CLI::App& app = cl.app;
  const std::string first = argc > 1 ? argv[1] : "";
  if (!first.empty() && first[0] != '-' &&
      app.get_subcommands([&](const CLI::App* sub) { return sub->get_name() == first; }).empty()) {
    const std::string nearest = NearestSubcommand(cl, first);
    std::cerr << "error: unknown command '" << argv[1] << "'"
              << (nearest.empty() ? "" : "; did you mean '" + nearest + "'?") << "\n(rehabopt --help lists them)\n";
    return kExitBadInput;
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? kExitOk : kExitBadInput;
  }

  try {
    if (cl.list->parsed()) {
      List();
      return kExitOk;
    }
    if (cl.check->parsed()) return Check(cl.check_paths, cl.check_resolved);
    if (cl.batch->parsed()) {
      if (cl.batch_resume.empty() == cl.batch_studies.empty()) {
        throw CLI::ValidationError("batch", "give study files, or --resume BATCH_DIR (not both)");
      }
      if (!cl.batch_resume.empty() && cl.batch_output_dir->count() > 0) {
        throw CLI::ValidationError("--output-dir", "cannot be combined with --resume: the batch stays in its folder");
      }
      for (const auto& f : cl.batch_studies) cl.batch_options.studies.emplace_back(f);
      cl.batch_options.resume = cl.batch_resume;
      cl.batch_options.output_dir = cl.output_dir;
      if (cl.batch_seed->count() > 0) cl.batch_options.seed = ParseSeed(cl.seed_text);
      cl.batch_options.executable = std::filesystem::read_symlink("/proc/self/exe");
      std::optional<MpiRanks> ranks = StartBatchRanks(cl);
      if (ranks && ranks->rank() > 0) {
        try {
          RunBatchRank(cl.batch_options, *ranks);
        } catch (const std::exception& e) {  // end the whole job rather than leave rank 0 waiting
          std::cerr << "error: rank " << ranks->rank() << ": " << e.what() << '\n';
          ranks->Abort(kExitInternal);
        }
        return kExitOk;
      }
      const BatchOutcome outcome = RunBatch(cl.batch_options, ranks ? &*ranks : nullptr);
      std::cout << (cl.format == "json" ? ToJson(outcome.manifest).dump(2) + "\n" : BatchTable(outcome.manifest, false));
      std::cerr << "batch folder: " << outcome.dir.string() << '\n';
      if (IsInterruptedExit(outcome.exit_code)) {
        std::cerr << "interrupted: continue with\n  rehabopt batch --resume " << outcome.dir.string() << '\n';
      }
      return outcome.exit_code;
    }
    if (cl.report->parsed()) {
      std::vector<std::filesystem::path> dirs(cl.report_dirs.begin(), cl.report_dirs.end());
      const std::filesystem::path html = !cl.report_output.empty() ? std::filesystem::path(cl.report_output)
                                         : dirs.size() == 1     ? dirs[0] / "report.html"
                                                                : std::filesystem::path("report.html");
      CheckOutputFile(html, {"report.html"});
      WriteReport(dirs, html);
      std::cerr << "report written to " << html.string() << " and " << std::filesystem::path(html).replace_extension(".md").string()
                << '\n';
      return kExitOk;
    }
    if (cl.export_cmd->parsed()) {
      const RecordFormat format = cl.export_format == "csv" ? RecordFormat::kCsv : RecordFormat::kJson;
      if (cl.export_output.empty()) {
        StreamRecord(cl.export_dir, cl.export_table, format, [](std::string_view text) { std::cout << text; });
        if (!std::cout.flush()) throw WriteError("stdout: cannot write the export");
      } else {
        CheckOutputFile(cl.export_output);
        WriteRecordFile(cl.export_dir, cl.export_table, format, cl.export_output);
      }
      return kExitOk;
    }
    // Under mpirun, rank 0 runs the study and the other ranks compute its sampled points and
    // share its Monte-Carlo samples.
    std::optional<MpiRanks> ranks;
    std::optional<EvaluationRanks> spread;
    if (LaunchedRanks() > 1) {
      if (!MpiBuiltIn()) throw MpiUnavailableError("started by mpirun, but " + std::string(HowToEnableMpi()));
      ranks.emplace();
      const int cores = HardwareCores();
      if (cl.run_options.threads == 0 && !cl.resume->count()) {
        cl.run_options.threads = std::max(1, cores / ranks->ranks_on_host());
      }
      if (ranks->rank() > 0) {
        InstallInterruptHandler();
        try {
          ServeStudyEvaluations(*ranks, cl.run_options.threads > 0 ? cl.run_options.threads
                                                                   : std::max(1, cores / ranks->ranks_on_host()));
        } catch (const std::exception& e) {  // end the whole job rather than leave rank 0 waiting
          std::cerr << "error: rank " << ranks->rank() << ": " << e.what() << '\n';
          ranks->Abort(kExitInternal);
        }
        return kExitOk;
      }
      spread.emplace(*ranks);
      cl.run_options.ranks = &*spread;
      std::cerr << "run: sampled points, multi-start starts and Monte-Carlo samples over " << ranks->size() << " MPI ranks ("
                << ranks->ranks_on_host() << " on " << ranks->host() << ", " << cores << " cores)\n";
    }
    cl.run_options.output_dir = cl.output_dir;
    cl.run_options.progress = ProgressMode(cl.progress);
    if (cl.run_seed->count() > 0) cl.run_options.seed = ParseSeed(cl.seed_text);
    Study study;
    if (cl.resume->count() > 0) {
      if (!cl.results_dir.empty()) throw CLI::ValidationError("--results-dir", "cannot be combined with --resume");
      if (cl.resume_dir.empty() && cl.study_path.empty()) {
        throw CLI::ValidationError("--resume", "give the results folder (--resume DIR) or the study file");
      }
      // A resume continues the run in DIR as it was resolved: what would say otherwise is refused.
      if (!cl.resume_dir.empty()) {
        if (!cl.study_path.empty()) {
          throw CLI::ValidationError("--resume", cl.resume_dir + " is resumed from its own study.resolved.toml; drop " +
                                                     cl.study_path + " (or give it alone, with a bare --resume, for "
                                                     "its newest run)");
        }
        for (const CLI::Option* o : {cl.run_output_dir, cl.run_sweep_point}) {
          if (o->count() > 0) {
            throw CLI::ValidationError(o->get_name(), "cannot be combined with --resume DIR: the run stays in DIR as "
                                                      "it was");
          }
        }
      }
      cl.run_options.resume = true;
      if (!cl.resume_dir.empty() && !std::filesystem::is_directory(cl.resume_dir)) {
        throw RecordError(cl.resume_dir + ": no such results folder to resume");
      }
      cl.run_options.results_dir = cl.resume_dir.empty() ? LatestRun(cl.output_dir, StudyToRun(cl).name)
                                                         : std::filesystem::path(cl.resume_dir);
      // The run continues exactly as it was resolved, whatever the study file says now.
      study = LoadStudy(cl.run_options.results_dir / "study.resolved.toml");
      std::cerr << "resuming " << cl.run_options.results_dir.string() << '\n';
    } else {
      if (cl.study_path.empty()) throw CLI::RequiredError("STUDY");
      study = StudyToRun(cl);
      cl.run_options.results_dir = cl.results_dir;
    }
    PrintWarnings(study);
    InstallInterruptHandler();
    if (cl.stop_with_parent > 0) StopWithParent(cl.stop_with_parent);
    const StudyOutcome outcome = RunStudy(std::move(study), cl.run_options);
    if (cl.format == "json") {
      std::cout << ToJson(outcome.summary).dump(2) << '\n';
    } else {
      std::cout << SummaryText(outcome.summary);
    }
    std::cout.flush();
    std::cerr << "results written to " << outcome.results_dir.string() << '\n';
    if (spread) {
      std::cerr << "over " << spread->size() << " MPI ranks: " << spread->points_spread() << " sampled points spread, "
                << spread->starts_handed_out() << " multi-start starts solved on other ranks, "
                << spread->evaluated_together() << " designs evaluated together (their Monte-Carlo samples shared)\n";
    }
    if (cl.run_options.resume && !IsInterruptedExit(outcome.exit_code) && outcome.summary.record &&
        outcome.summary.record->computed == 0) {
      std::cerr << "the run was already complete: every evaluation was served from its record, none computed\n";
    }
    if (IsInterruptedExit(outcome.exit_code)) {
      std::cerr << "interrupted: every finished evaluation is in the record; continue with\n  rehabopt run --resume "
                << outcome.results_dir.string() << '\n';
    }
    return outcome.exit_code;
  } catch (const CLI::Error& e) {
    std::cerr << "error: " << e.what() << '\n';
    return kExitBadInput;
  } catch (const StudyError& e) {
    return ReportStudyError(e);
  } catch (const RecordError& e) {
    std::cerr << "error: " << e.what() << '\n';
    return kExitBadInput;
  } catch (const MpiUnavailableError& e) {
    std::cerr << "error: " << e.what() << '\n';
    return kExitUnavailable;
  } catch (const WriteError& e) {
    std::cerr << "error: " << e.what() << '\n';
    return kExitInternal;
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << '\n';
    return kExitInternal;
  }
}
