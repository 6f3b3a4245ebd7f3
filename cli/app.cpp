#include "cli/app.hpp"

#include "engine/version.hpp"

#include <algorithm>
#include <charconv>
#include <limits>

namespace rehabopt {
namespace {

CLI::Validator SeedValidator() {
  return CLI::Validator(
      [](std::string& text) {
        return ParseSeed(text) ? std::string() : "the seed must be a whole number from 0 to 9223372036854775807, got " + text;
      },
      "0..2^63-1");
}

std::string ExitCodeFooter() {
  std::string text = "Exit codes:";
  for (const ExitCodeText& e : ExitCodeTexts()) text += " " + std::to_string(e.code) + " " + e.meaning + ";";
  text.back() = '.';
  return text;
}

}  // namespace

std::optional<std::uint64_t> ParseSeed(const std::string& text) {
  std::uint64_t v = 0;
  const auto r = std::from_chars(text.data(), text.data() + text.size(), v);
  if (text.empty() || r.ec != std::errc() || r.ptr != text.data() + text.size() ||
      v > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max())) {
    return std::nullopt;
  }
  return v;
}

std::string NearestSubcommand(const CommandLine& cl, const std::string& word) {
  // Levenshtein distance, one row at a time.
  auto distance = [](const std::string& a, const std::string& b) {
    std::vector<std::size_t> row(b.size() + 1);
    for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
    for (std::size_t i = 1; i <= a.size(); ++i) {
      std::size_t diagonal = row[0];
      row[0] = i;
      for (std::size_t j = 1; j <= b.size(); ++j) {
        const std::size_t above = row[j];
        row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
        diagonal = above;
      }
    }
    return row[b.size()];
  };
  std::string best;
  std::size_t best_distance = word.size() / 2 + 1;
  for (const CLI::App* sub : cl.app.get_subcommands([](const CLI::App*) { return true; })) {
    const std::size_t d = distance(word, sub->get_name());
    if (d < best_distance) best = sub->get_name(), best_distance = d;
  }
  return best;
}

const std::vector<ExitCodeText>& ExitCodeTexts() {
  static const std::vector<ExitCodeText> texts{
      {kExitOk, "ok"},
      {kExitInternal, "internal error, or a file of the results folder cannot be written"},
      {kExitBadInput, "bad command line or study file, or a results folder that cannot be used"},
      {kExitUnavailable, "back-end not built in"},
      {kExitSolverFailed, "solver or evaluation failed"},
      {kExitNoFeasible, "no feasible design found"},
      {kExitInterrupted, "interrupted by Ctrl-C (resume with --resume); 143 by SIGTERM, 129 by SIGHUP"}};
  return texts;
}

CommandLine::CommandLine() {
  app.set_version_flag("--version", std::string("rehabopt ") + kVersion);
  app.require_subcommand(1);
  app.footer(ExitCodeFooter());
  const CLI::Range thread_range(1, kMaxThreads);

  run = app.add_subcommand("run", "Run a study, print its summary and write its results folder");
  run->add_option("STUDY", study_path, "Study file (TOML); optional with --resume DIR");
  run_output_dir = run->add_option("--output-dir", output_dir, "Folder that receives <study>/<run-id>/ (with a bare "
                                                              "--resume: where to look for the newest run)")
                       ->capture_default_str();
  resume = run->add_option("--resume", resume_dir,
                           "Continue an interrupted run in its results folder DIR (bare: the newest run of STUDY "
                           "under --output-dir); finished evaluations are served from its record")
               ->expected(0, 1);
  run_sweep_point = run->add_option("--sweep-point", sweep_point, "Run point K (0-based) of the study's [sweep] alone")
                        ->check(CLI::NonNegativeNumber);
  run->add_option("--results-dir", results_dir, "Write into exactly this folder (new or empty) instead of "
                                                "<output-dir>/<study>/<run-id>/");
  run->add_option("--progress", progress, "Progress on stderr: auto (a bar on a terminal, lines every 10 s "
                                          "otherwise), bar, lines or off")
      ->check(CLI::IsMember({"auto", "bar", "lines", "off"}))
      ->capture_default_str();
  run->add_option("--threads", run_options.threads, "Worker threads (default: all cores; a resumed run: the run's)")
      ->check(thread_range);
  run_seed = run->add_option("--seed", seed_text, "Random seed, 0 to 2^63-1 (overrides [study] seed)")
                 ->check(SeedValidator());
  run->add_option("--format", format, "Summary on stdout: table or json")
      ->check(CLI::IsMember({"table", "json"}))
      ->capture_default_str();
  // Given by `batch` to the runs it starts: they stop (recording) if the batch dies.
  run->add_option("--stop-with-parent", stop_with_parent, "Stop like Ctrl-C when process PID ends")->group("");

  check = app.add_subcommand("check", "Validate study files without running them: every error of each file at once");
  check->add_option("STUDY", check_paths, "Study files (TOML)")->required();
  check->add_flag("--resolved", check_resolved,
                  "Print each study as it would run (study.resolved.toml: every default filled in)");

  list = app.add_subcommand("list", "List the problems, evaluators and solver back-ends of this build");

  batch = app.add_subcommand(
      "batch", "Run many studies (and every point of their sweeps) in parallel, each in its own process and results "
               "folder, and compare their optima");
  batch->add_option("STUDY", batch_studies, "Study files (TOML)");
  batch->add_option("--jobs", batch_options.jobs, "Studies at once (default: min(studies, cores))")
      ->check(thread_range);
  jobs_per_rank = batch->add_option("--jobs-per-rank", batch_options.jobs_per_rank,
                                    "Under mpirun: studies at once per MPI rank (default: 1)")
                      ->check(thread_range);
  batch->add_option("--threads", batch_options.threads,
                    "Worker threads per study (default: cores / jobs; under mpirun, a host's cores / (its ranks x "
                    "jobs per rank))")
      ->check(thread_range);
  batch_output_dir = batch->add_option("--output-dir", output_dir, "Folder that receives the batch folder batch/<id>/")
                         ->capture_default_str();
  batch_seed = batch->add_option("--seed", seed_text, "Random seed for every study, 0 to 2^63-1 (overrides [study] "
                                                      "seed)")
                   ->check(SeedValidator());
  batch->add_option("--format", format, "Comparison on stdout: table or json (the manifest, batch.json)")
      ->check(CLI::IsMember({"table", "json"}))
      ->capture_default_str();
  batch->add_option("--resume", batch_resume, "Continue the batch in this batch folder: finished studies are kept, "
                                              "interrupted ones resumed, the rest started");

  report = app.add_subcommand(
      "report", "Write a self-contained HTML report (and a Markdown summary beside it) of one or more results folders");
  report->add_option("RESULTS", report_dirs, "Results folders")->required();
  report->add_option("--output", report_output,
                     "HTML file to write (default: RESULTS/report.html for one folder, report.html for several); the "
                     "Markdown goes beside it as .md");

  export_cmd = app.add_subcommand("export", "Write the evaluation record of a results folder as a table");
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
}

}  // namespace rehabopt
