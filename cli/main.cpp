// rehabopt: run, check and list design studies. Exit codes are fixed (engine/run.hpp,
// README "Exit codes"): errors of the user are 2/3, outcomes 4/5, our own bugs 1.
#include <CLI/CLI.hpp>

#include <charconv>
#include <csignal>
#include <limits>
#include <optional>
#include <fstream>
#include <iostream>
#include <unistd.h>

#include "engine/batch.hpp"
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

std::string Spelled(const std::string& base, Quantity q) { return AcceptedSpellings(base, q); }

void List() {
  std::cout << "problems:\n";
  for (const ProblemSpec& p : ProblemRegistry()) {
    std::cout << "  " << p.kind << "\n    " << p.description << "\n    parameters:\n";
    for (const auto& par : p.parameters) {
      std::cout << "      " << Spelled(par.name, par.quantity) << "  " << par.description << '\n';
    }
  }
  std::cout << "evaluators:\n";
  for (const EvaluatorSpec& e : EvaluatorRegistry()) {
    std::cout << "  " << e.name << "  (problem " << e.problem_kind << ")\n    " << e.description << '\n';
    for (const auto& s : e.settings) std::cout << "    setting " << Spelled(s.name, s.quantity) << "  " << s.description << '\n';
    const auto instance = e.make(e.Defaults());
    for (const auto& o : instance->outputs()) {
      std::cout << "    output  " << Spelled(o.name, o.quantity) << "  " << o.description << '\n';
    }
  }
  std::cout << "analyses:\n";
  for (const AnalysisSpec& a : AnalysisRegistry()) {
    std::cout << "  " << a.name << "  (problem " << a.problem_kind << ")\n    " << a.description << '\n';
    for (const auto& s : a.settings) std::cout << "    setting " << Spelled(s.name, s.quantity) << "  " << s.description << '\n';
  }
  std::cout << "solver back-ends:\n";
  for (const BackendInfo& b : ListBackends()) {
    std::cout << "  " << b.name << "  " << b.description;
    if (!b.available) std::cout << "  [unavailable: " << b.how_to_enable << "]";
    std::cout << '\n';
  }
}
// The first Ctrl-C (or SIGTERM) asks the solvers to stop after their current evaluations,
// so that everything is recorded; a second one ends the process at once.
extern "C" void OnInterrupt(int) {
  RequestInterrupt();
  static const char note[] = "\nrehabopt: stopping after the current evaluations (Ctrl-C again to abort)\n";
  [[maybe_unused]] const auto n = write(STDERR_FILENO, note, sizeof note - 1);
  struct sigaction dfl {};
  dfl.sa_handler = SIG_DFL;
  sigaction(SIGINT, &dfl, nullptr);
  sigaction(SIGTERM, &dfl, nullptr);
}

void InstallInterruptHandler() {
  struct sigaction sa {};
  sa.sa_handler = OnInterrupt;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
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

// A seed is a whole number in [0, 2^63 - 1] (the record keeps it as a signed 64-bit
// integer), written in decimal digits only.
std::optional<std::uint64_t> ParseSeed(const std::string& text) {
  std::uint64_t v = 0;
  const auto r = std::from_chars(text.data(), text.data() + text.size(), v);
  if (text.empty() || r.ec != std::errc() || r.ptr != text.data() + text.size() ||
      v > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max())) {
    return std::nullopt;
  }
  return v;
}

CLI::Validator SeedValidator() {
  return CLI::Validator(
      [](std::string& text) {
        return ParseSeed(text) ? std::string() : "the seed must be a whole number from 0 to 9223372036854775807, got " + text;
      },
      "0..2^63-1");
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
  CLI::App app{"rehabopt: design optimisation of rehabilitation robots"};
  app.set_version_flag("--version", std::string("rehabopt ") + REHABOPT_VERSION);
  app.require_subcommand(1);
  app.footer("Exit codes: 0 ok, 1 internal error, 2 bad command line or study file, 3 back-end not built in, "
             "4 solver or evaluation failed, 5 no feasible design found, 130 interrupted (resume with --resume).");

  std::string study_path;
  RunOptions run_options;
  std::string output_dir = "results", format = "table";
  std::string seed_text;  // checked by SeedValidator, read by ParseSeed
  CLI::App* run = app.add_subcommand("run", "Run a study, print its summary and write its results folder");
  run->add_option("STUDY", study_path, "Study file (TOML); optional with --resume DIR");
  run->add_option("--output-dir", output_dir, "Folder that receives <study>/<run-id>/")->capture_default_str();
  std::string resume_dir, results_dir, progress = "auto";
  CLI::Option* resume_opt =
      run->add_option("--resume", resume_dir,
                      "Continue an interrupted run in its results folder DIR (bare: the newest run of STUDY under "
                      "--output-dir); finished evaluations are served from its record")
          ->expected(0, 1);
  int sweep_point = -1;
  run->add_option("--sweep-point", sweep_point, "Run point K (0-based) of the study's [sweep] alone")
      ->check(CLI::NonNegativeNumber);
  run->add_option("--results-dir", results_dir, "Write into exactly this folder (new or empty) instead of "
                                                "<output-dir>/<study>/<run-id>/");
  run->add_option("--progress", progress, "Progress on stderr: auto (a bar on a terminal, lines every 10 s "
                                          "otherwise), bar, lines or off")
      ->check(CLI::IsMember({"auto", "bar", "lines", "off"}))
      ->capture_default_str();
  const CLI::Range thread_range(1, kMaxThreads);
  run->add_option("--threads", run_options.threads, "Worker threads (default: all cores; a resumed run: the run's)")
      ->check(thread_range);
  CLI::Option* seed_opt =
      run->add_option("--seed", seed_text, "Random seed, 0 to 2^63-1 (overrides [study] seed)")->check(SeedValidator());
  run->add_option("--format", format, "Summary on stdout: table or json")
      ->check(CLI::IsMember({"table", "json"}))
      ->capture_default_str();

  std::string check_path;
  CLI::App* check = app.add_subcommand("check", "Validate a study file without running it");
  check->add_option("STUDY", check_path, "Study file (TOML)")->required();

  CLI::App* list = app.add_subcommand("list", "List the problems, evaluators and solver back-ends of this build");

  BatchOptions batch_options;
  std::string batch_resume;
  std::vector<std::string> batch_studies;
  CLI::App* batch = app.add_subcommand(
      "batch", "Run many studies (and every point of their sweeps) in parallel, each in its own process and results "
               "folder, and compare their optima");
  batch->add_option("STUDY", batch_studies, "Study files (TOML)");
  batch->add_option("--jobs", batch_options.jobs, "Studies at once (default: min(studies, cores))")
      ->check(thread_range);
  batch->add_option("--threads", batch_options.threads, "Worker threads per study (default: cores / jobs)")
      ->check(thread_range);
  batch->add_option("--output-dir", output_dir, "Folder that receives each <study>/<run-id>/ and batch/<id>/")
      ->capture_default_str();
  CLI::Option* batch_seed = batch->add_option("--seed", seed_text, "Random seed for every study, 0 to 2^63-1 (overrides "
                                                              "[study] seed)")
                                ->check(SeedValidator());
  batch->add_option("--format", format, "Comparison on stdout: table or json (the manifest, batch.json)")
      ->check(CLI::IsMember({"table", "json"}))
      ->capture_default_str();
  batch->add_option("--resume", batch_resume, "Continue the batch in this batch folder: finished studies are kept, "
                                              "interrupted ones resumed, the rest started");

  std::vector<std::string> report_dirs;
  std::string report_output;
  CLI::App* report = app.add_subcommand(
      "report", "Write a self-contained HTML report (and a Markdown summary beside it) of one or more results folders");
  report->add_option("RESULTS", report_dirs, "Results folders")->required();
  report->add_option("--output", report_output,
                     "HTML file to write (default: RESULTS/report.html for one folder, report.html for several); the "
                     "Markdown goes beside it as .md");

  std::string export_dir, export_format = "csv", export_table = "history", export_output;
  CLI::App* export_cmd = app.add_subcommand("export", "Write the evaluation record of a results folder as a table");
  export_cmd->add_option("RESULTS", export_dir, "Results folder (has record.sqlite)")->required();
  export_cmd->add_option("--format", export_format, "csv or json")
      ->check(CLI::IsMember({"csv", "json"}))
      ->capture_default_str();
  export_cmd->add_option("--table", export_table,
                         "history (each solver run's evaluations in order, served ones included) or evaluations "
                         "(what was computed, as it finished)")
      ->check(CLI::IsMember({"history", "evaluations"}))
      ->capture_default_str();
  export_cmd->add_option("--output", export_output, "File to write (default: stdout)");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? kExitOk : kExitBadInput;
  }

  try {
    if (list->parsed()) {
      List();
      return kExitOk;
    }
    if (check->parsed()) {
      const std::vector<Study> studies = LoadStudies(check_path);
      const Study& s = studies.front();
      std::cout << check_path << ": ok (" << s.problem->kind << ", " << s.design.size() << " design variables, "
                << s.constraints.size() << " constraints, " << s.solvers.size() << " solver runs";
      if (studies.size() > 1) std::cout << "; a sweep of " << studies.size() << " studies";
      std::cout << ")\n";
      return kExitOk;
    }
    if (batch->parsed()) {
      if (batch_resume.empty() == batch_studies.empty()) {
        throw CLI::ValidationError("batch", "give study files, or --resume BATCH_DIR (not both)");
      }
      for (const auto& f : batch_studies) batch_options.studies.emplace_back(f);
      batch_options.resume = batch_resume;
      batch_options.output_dir = output_dir;
      if (batch_seed->count() > 0) batch_options.seed = ParseSeed(seed_text);
      batch_options.executable = std::filesystem::read_symlink("/proc/self/exe");
      const BatchOutcome outcome = RunBatch(batch_options);
      std::cout << (format == "json" ? outcome.manifest.dump(2) + "\n" : BatchTable(outcome.manifest, false));
      std::cerr << "batch folder: " << outcome.dir.string() << '\n';
      if (outcome.exit_code == kExitInterrupted) {
        std::cerr << "interrupted: continue with\n  rehabopt batch --resume " << outcome.dir.string() << '\n';
      }
      return outcome.exit_code;
    }
    if (report->parsed()) {
      std::vector<std::filesystem::path> dirs(report_dirs.begin(), report_dirs.end());
      const std::filesystem::path html = !report_output.empty() ? std::filesystem::path(report_output)
                                         : dirs.size() == 1     ? dirs[0] / "report.html"
                                                                : std::filesystem::path("report.html");
      WriteReport(dirs, html);
      std::cerr << "report written to " << html.string() << " and " << std::filesystem::path(html).replace_extension(".md").string()
                << '\n';
      return kExitOk;
    }
    if (export_cmd->parsed()) {
      const RecordTable table = ReadRecord(export_dir, export_table);
      const std::string text = export_format == "csv" ? RecordCsv(table) : RecordJson(table).dump(2) + "\n";
      if (export_output.empty()) {
        std::cout << text;
      } else {
        std::ofstream out(export_output, std::ios::binary);
        if (!(out << text) || !out.flush()) throw RecordError("cannot write " + export_output);
      }
      return kExitOk;
    }
    run_options.output_dir = output_dir;
    run_options.progress = ProgressMode(progress);
    if (seed_opt->count() > 0) run_options.seed = ParseSeed(seed_text);
    Study study;
    if (resume_opt->count() > 0) {
      if (!results_dir.empty()) throw CLI::ValidationError("--results-dir", "cannot be combined with --resume");
      if (resume_dir.empty() && study_path.empty()) {
        throw CLI::ValidationError("--resume", "give the results folder (--resume DIR) or the study file");
      }
      run_options.resume = true;
      if (!resume_dir.empty() && !std::filesystem::is_directory(resume_dir)) {
        throw RecordError(resume_dir + ": no such results folder to resume");
      }
      run_options.results_dir =
          resume_dir.empty() ? LatestRun(output_dir, LoadStudy(study_path).name) : std::filesystem::path(resume_dir);
      // The run continues exactly as it was resolved, whatever the study file says now.
      study = LoadStudy(run_options.results_dir / "study.resolved.toml");
      std::cerr << "resuming " << run_options.results_dir.string() << '\n';
    } else {
      if (study_path.empty()) throw CLI::RequiredError("STUDY");
      std::vector<Study> studies = LoadStudies(study_path);
      if (sweep_point >= static_cast<int>(studies.size())) {
        throw CLI::ValidationError("--sweep-point", std::to_string(sweep_point) + " is not a point of " + study_path +
                                                        ", which makes " + std::to_string(studies.size()) + " studies");
      }
      if (sweep_point < 0 && studies.size() > 1) {
        throw StudyError({study_path + ": its [sweep] makes " + std::to_string(studies.size()) +
                          " studies; run them with `rehabopt batch " + study_path +
                          "`, or one with --sweep-point K (0 to " + std::to_string(studies.size() - 1) + ")"});
      }
      study = std::move(studies[sweep_point < 0 ? 0 : sweep_point]);
      run_options.results_dir = results_dir;
    }
    InstallInterruptHandler();
    const StudyOutcome outcome = RunStudy(std::move(study), run_options);
    if (format == "json") {
      std::cout << outcome.summary.dump(2) << '\n';
    } else {
      std::cout << SummaryText(outcome.summary);
    }
    std::cout.flush();
    std::cerr << "results written to " << outcome.results_dir.string() << '\n';
    if (run_options.resume && outcome.exit_code != kExitInterrupted && outcome.summary.contains("record") &&
        outcome.summary["record"]["computed"] == 0) {
      std::cerr << "the run was already complete: every evaluation was served from its record, none computed\n";
    }
    if (outcome.exit_code == kExitInterrupted) {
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
  } catch (const WriteError& e) {
    std::cerr << "error: " << e.what() << '\n';
    return kExitInternal;
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << '\n';
    return kExitInternal;
  }
}
