// rehabopt: run, check and list design studies. Exit codes are fixed (engine/run.hpp,
// README "Exit codes"): errors of the user are 2/3, outcomes 4/5, our own bugs 1.
#include <CLI/CLI.hpp>

#include <iostream>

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
}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"rehabopt: design optimisation of rehabilitation robots"};
  app.set_version_flag("--version", std::string("rehabopt ") + REHABOPT_VERSION);
  app.require_subcommand(1);
  app.footer("Exit codes: 0 ok, 1 internal error, 2 bad command line or study file, 3 back-end not built in, "
             "4 solver or evaluation failed, 5 no feasible design found.");

  std::string study_path;
  RunOptions run_options;
  std::string output_dir = "results", format = "table";
  std::uint64_t seed = 0;
  CLI::App* run = app.add_subcommand("run", "Run a study, print its summary and write its results folder");
  run->add_option("STUDY", study_path, "Study file (TOML)")->required();
  run->add_option("--output-dir", output_dir, "Folder that receives <study>/<run-id>/")->capture_default_str();
  run->add_option("--threads", run_options.threads, "Worker threads (default: all cores)")->check(CLI::PositiveNumber);
  CLI::Option* seed_opt = run->add_option("--seed", seed, "Random seed (overrides [study] seed)");
  run->add_option("--format", format, "Summary on stdout: table or json")
      ->check(CLI::IsMember({"table", "json"}))
      ->capture_default_str();

  std::string check_path;
  CLI::App* check = app.add_subcommand("check", "Validate a study file without running it");
  check->add_option("STUDY", check_path, "Study file (TOML)")->required();

  CLI::App* list = app.add_subcommand("list", "List the problems, evaluators and solver back-ends of this build");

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
      const Study s = LoadStudy(check_path);
      std::cout << check_path << ": ok (" << s.problem->kind << ", " << s.design.size() << " design variables, "
                << s.constraints.size() << " constraints, " << s.solvers.size() << " solver runs)\n";
      return kExitOk;
    }
    Study study = LoadStudy(study_path);
    run_options.output_dir = output_dir;
    if (seed_opt->count() > 0) run_options.seed = seed;
    const StudyOutcome outcome = RunStudy(std::move(study), run_options);
    if (format == "json") {
      std::cout << outcome.summary.dump(2) << '\n';
    } else {
      std::cout << SummaryText(outcome.summary);
    }
    std::cout.flush();
    std::cerr << "results written to " << outcome.results_dir.string() << '\n';
    return outcome.exit_code;
  } catch (const StudyError& e) {
    return ReportStudyError(e);
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << '\n';
    return kExitInternal;
  }
}
