// The rehabopt executable end to end on the shipped studies: exit codes, the summary's
// numbers against the paper and against closed forms, the results folder, bad input.
#include <gtest/gtest.h>

#include <sstream>

#include "cli_fixture.hpp"
#include "evaluators/registry.hpp"

#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <numbers>
#include <set>

namespace {
namespace fs = std::filesystem;
using nlohmann::json;

class Cli : public rehabopt_test::CliTest {};
using rehabopt_test::Result;
using rehabopt_test::Slurp;

const json& Point(const json& summary, const std::string& label) {
  for (const json& p : summary["points"]) {
    if (p["label"] == label) return p;
  }
  throw std::runtime_error("no point " + label);
}

TEST_F(Cli, PaperStudyReproducesThePaper) {
  const Result r = Run("run " + Study("exo_gh_paper.toml") + " --format json --output-dir " + results().string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json s = json::parse(r.out);
  // The paper's choice, Section 2.2: mu = 0.935, theta2* = 139 deg.
  const json& paper = Point(s, "paper (30, 45) deg");
  // The design as the study writes it, not its round trip through radians (29.999999999999996).
  EXPECT_EQ(paper["design"]["alpha_deg"].get<double>(), 30.0);
  EXPECT_EQ(s["design_variables"][0]["initial"].get<double>(), 30.0);
  EXPECT_NEAR(paper["metrics"]["manipulability.mu_max"].get<double>(), 0.935, 0.001);
  EXPECT_NEAR(paper["metrics"]["singular_flexion_angle.angle_deg"].get<double>(), 139.0, 0.5);
  EXPECT_TRUE(paper["feasible"].get<bool>());
  // The grid: 91 x 91 nodes over [0, 90]^2, every one evaluated.
  const json& run = s["runs"][0];
  EXPECT_EQ(run["termination"], "all_points_evaluated");
  EXPECT_EQ(run["evaluations"], 91 * 91);
  // Fig. 5's region, counted independently here from Eq. 13 in closed form.
  int feasible = 0;
  double a_min = 1e9, a_max = -1e9;
  const double deg = std::numbers::pi / 180;
  for (int a = 0; a <= 90; ++a) {
    for (int b = 0; b <= 90; ++b) {
      const double sb = std::sin(b * deg), cab = std::cos(a * deg) * std::cos(b * deg);
      const double mu = std::hypot(sb, cab);
      const double theta = std::atan2(cab, -sb) / deg;  // zero of sb sin t + cab cos t in (90, 180]
      if (mu >= 0.85 - 1e-8 && mu <= 0.95 + 1e-8 && theta >= 135 - 1e-8 && theta <= 150 + 1e-8 && mu > 0) {
        ++feasible;
        a_min = std::min<double>(a_min, a), a_max = std::max<double>(a_max, a);
      }
    }
  }
  const json& region = run["feasible_region"];
  EXPECT_EQ(region["feasible_nodes"].get<int>(), feasible);
  EXPECT_EQ(region["extents"]["alpha_deg"][0].get<double>(), a_min);
  EXPECT_EQ(region["extents"]["alpha_deg"][1].get<double>(), a_max);
  // The paper's choice lies inside the region.
  EXPECT_GE(30.0, a_min);
  EXPECT_LE(30.0, a_max);
  EXPECT_TRUE(s["reference_dominance"]["dominated"].get<bool>());

  // The results folder: resolved study, record with one row per evaluation, summaries.
  const fs::path dir = s["study"]["results_dir"].get<std::string>();
  for (const char* f : {"study.resolved.toml", "evaluations.csv", "summary.json", "summary.md"}) {
    EXPECT_TRUE(fs::exists(dir / f)) << f;
  }
  std::ifstream csv(dir / "evaluations.csv");
  int lines = 0;
  for (std::string line; std::getline(csv, line);) ++lines;
  EXPECT_EQ(lines, 1 + 91 * 91);
  EXPECT_EQ(json::parse(Slurp(dir / "summary.json")), s);
  EXPECT_NE(Slurp(dir / "study.resolved.toml").find("[run]"), std::string::npos);
}

TEST_F(Cli, OptimalStudyBeatsGridAndPaper) {
  const Result r = Run("run " + Study("exo_gh_optimal.toml") + " --format json --threads 2 --output-dir " +
                       results().string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json s = json::parse(r.out);
  // Closed form: both constraints active, mu_max = 0.95 and theta2* = 150 deg, so
  // sin b = 0.95 / sqrt(1 + tan^2 30), cos a cos b = tan 30 sin b, objective = |det J(135)|.
  const double t = std::tan(std::numbers::pi / 6);
  const double sb = 0.95 / std::sqrt(1 + t * t), cab = t * sb;
  const double optimum = std::sqrt(0.5) * (sb - cab);
  const double grid = Point(s, "grid best")["objective"].get<double>();
  for (const char* backend : {"nlopt:LN_COBYLA", "nlopt:LD_SLSQP", "ipopt", "nlopt:GN_ISRES", "multistart:nlopt:LN_COBYLA"}) {
    const json& p = Point(s, std::string(backend) + " best");
    EXPECT_TRUE(p["feasible"].get<bool>()) << backend;
    EXPECT_NEAR(p["objective"].get<double>(), optimum, 1e-6) << backend;
    EXPECT_GE(p["objective"].get<double>(), grid - 1e-9) << backend;
  }
  EXPECT_NEAR(Point(s, "nlopt:LD_SLSQP best")["design"]["beta_deg"].get<double>(), std::asin(sb) * 180 / std::numbers::pi, 1e-4);
  EXPECT_LT(Point(s, "paper (30, 45) deg")["objective"].get<double>(), 0.1);
  const json& dom = s["reference_dominance"];
  EXPECT_TRUE(dom["dominated"].get<bool>());
  EXPECT_EQ(dom["dominated_by_reported_points"].size(), 6u);
  // Every one of the 16 starts reaches the same optimum: it is unique in the box.
  for (const json& run : s["runs"]) {
    if (run["backend"] != "multistart:nlopt:LN_COBYLA") continue;
    ASSERT_EQ(run["distinct_optima"].size(), 1u);
    EXPECT_EQ(run["distinct_optima"][0]["starts"], 16);
    EXPECT_EQ(run["starts"].size(), 16u);
  }
}

TEST_F(Cli, TargetStudyHitsTheClosedFormWithEveryBackEnd) {
  const Result r = Run("run " + Study("exo_gh_target.toml") + " --format json --output-dir " + results().string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json s = json::parse(r.out);
  const double t = std::tan(std::numbers::pi / 6);
  const double sb = 0.95 / std::sqrt(1 + t * t), cab = t * sb;
  const double beta = std::asin(sb), alpha = std::acos(cab / std::cos(beta));
  for (const char* backend : {"ceres", "ipopt", "nlopt:LN_BOBYQA"}) {
    const json& p = Point(s, std::string(backend) + " best");
    EXPECT_LT(p["objective"].get<double>(), 1e-16) << backend;
    EXPECT_NEAR(p["design"]["alpha_deg"].get<double>(), alpha * 180 / std::numbers::pi, 1e-6) << backend;
    EXPECT_NEAR(p["design"]["beta_deg"].get<double>(), beta * 180 / std::numbers::pi, 1e-6) << backend;
  }
  // The paper's choice misses by (0.935 - 0.95) / 0.01 and (139.1 - 150) / 1.
  EXPECT_NEAR(Point(s, "paper (30, 45) deg")["objective"].get<double>(),
              std::pow((0.9354143 - 0.95) / 0.01, 2) + std::pow(139.1066054 - 150.0, 2), 1e-4);
}

// exo_gh_pareto: rest-pose |det J(0)| = cos a cos b against the margin of the singular
// angle beyond 135 deg. With alpha = 0 the singular angles are 90 + beta and beta - 90, so
// the margin is min(beta - 45, 90 - beta) deg and |det J(0)| = cos beta: the analytic front
// for margins 0..22.5 deg. No design may beat it; the sweep must reach it.
// `bins`: how many of the 5-degree margin bands the sweep's near-front points must reach
// (weighted sums spread less evenly than epsilon levels, a known trait of the method).
void ExpectAnalyticFront(const json& s, std::size_t bins) {
  const std::string det = "manipulability.min_abs_det", margin = "singular_flexion_angle.margin_deg";
  const double deg = std::numbers::pi / 180;
  int on_front = 0;
  std::set<int> margins_covered;
  for (const json& m : s["pareto"]["front"]) {
    const double d = m["objectives"][det], g = m["objectives"][margin];
    ASSERT_GE(g, -1e-6);
    ASSERT_LE(g, 22.5 + 1e-6);
    const double best = std::cos((45.0 + g) * deg);
    EXPECT_LE(d, best + 1e-6) << "beats the analytic front at margin " << g;
    if (m["run"].get<std::string>().rfind("grid", 0) != 0 && d > best - 1e-3) {
      ++on_front;
      margins_covered.insert(static_cast<int>(g / 5));  // 0-5, 5-10, ... deg
    }
  }
  EXPECT_GE(on_front, 10);
  EXPECT_GE(margins_covered.size(), bins);  // the sweep spreads along the front
  EXPECT_TRUE(s["reference_dominance"]["dominated"].get<bool>());
  EXPECT_GT(s["reference_dominance"]["dominating_front_points"].size(), 0u);
}

TEST_F(Cli, ParetoStudyTracesTheAnalyticFront) {
  const Result r = Run("run " + Study("exo_gh_pareto.toml") + " --format json --output-dir " + results().string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  ExpectAnalyticFront(json::parse(r.out), 5);
  // The weighted-sum sweep, on the same study.
  std::string text = Slurp(Study("exo_gh_pareto.toml"));
  text.replace(text.find("epsilon_constraint"), 18, "weighted_sum");
  const Result w = Run("run " + Write("ws.toml", text) + " --format json --output-dir " + results().string());
  ASSERT_EQ(w.exit_code, 0) << w.err;
  const json ws = json::parse(w.out);
  EXPECT_EQ(ws["pareto"]["method"], "weighted_sum");
  ExpectAnalyticFront(ws, 3);
}

TEST_F(Cli, TableSummaryNamesEveryRun) {
  const Result r = Run("run " + Study("exo_gh_optimal.toml") + " --output-dir " + results().string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* s : {"nlopt:LN_COBYLA", "nlopt:LD_SLSQP", "nlopt:GN_ISRES", "grid", "xtol_reached",
                        "paper (30, 45) deg", "is dominated"}) {
    EXPECT_NE(r.out.find(s), std::string::npos) << s;
  }
  EXPECT_NE(r.err.find("results written to"), std::string::npos);
}

TEST_F(Cli, EveryShippedStudyChecksAndTheExoskeletonOnesRun) {
  int studies = 0;
  for (const auto& f : fs::directory_iterator(std::string(REHABOPT_SOURCE_DIR) + "/studies")) {
    if (f.path().extension() != ".toml") continue;
    ++studies;
    const Result r = Run("check " + f.path().string());
    EXPECT_EQ(r.exit_code, 0) << f.path();
    EXPECT_EQ(r.err.find("warning"), std::string::npos) << r.err;  // no outdated key
  }
  EXPECT_GE(studies, 8);
  for (const char* study : {"exo_workspace.toml", "exo_trajectory.toml"}) {
    const Result r = Run("run " + Study(study) + " --format json --output-dir " + results().string());
    ASSERT_EQ(r.exit_code, 0) << study << r.err;
    const json s = json::parse(r.out);
    ASSERT_GE(s["analyses"].size(), 1u);
    const fs::path dir = s["study"]["results_dir"].get<std::string>();
    EXPECT_TRUE(fs::exists(dir / s["analyses"][0]["files"][0].get<std::string>())) << study;
    if (std::string(study) == "exo_workspace.toml") {  // the paper's passive-joint counts
      EXPECT_EQ(s["analyses"][1]["values"]["passive_dof_shoulder"], 2);
      EXPECT_EQ(s["analyses"][1]["values"]["passive_dof_system"], 4);
      const json& chain = s["analyses"][2]["values"];  // the shoulder closed chain
      EXPECT_LT(chain["max_closed_form_residual"].get<double>(), 1e-9);
      EXPECT_GT(chain["ceres_checked_poses"].get<double>(), 100);
      EXPECT_LT(chain["max_ceres_gap"].get<double>(), 1e-9);
      EXPECT_EQ(chain["printed_theta3_right_fraction"].get<double>(), 0.0);
    }
  }
}

TEST_F(Cli, CheckAndListAndHelp) {
  EXPECT_EQ(Run("check " + Study("exo_gh_paper.toml")).exit_code, 0);
  const Result list = Run("list");
  EXPECT_EQ(list.exit_code, 0);
  for (const char* s : {"exoskeleton.gh_joint", "manipulability", "singular_flexion_angle", "grid", "nlopt:LN_COBYLA",
                        "nlopt:GN_ISRES", "nlopt:LD_SLSQP", "ipopt"}) {
    EXPECT_NE(list.out.find(s), std::string::npos) << s;
  }
  // Every setting is listed with its type, default and range, every parameter with its range.
  std::size_t settings = 0, summaries = 0, parameters = 0, ranges = 0;
  std::istringstream lines(list.out);
  for (std::string line; std::getline(lines, line);) {
    settings += line.rfind("    setting ", 0) == 0;
    summaries += line.find(", default ") != std::string::npos &&
                 (line.find(" to ") != std::string::npos || line.find(" one of \"") != std::string::npos);
    parameters += line.rfind("      ", 0) == 0 && line.find("physical range") == std::string::npos &&
                  line.rfind("       ", 0) != 0;
    ranges += line.find("physical range [") != std::string::npos;
  }
  EXPECT_GT(settings, 60u);
  EXPECT_EQ(settings, summaries);
  EXPECT_GT(parameters, 10u);
  EXPECT_EQ(parameters, ranges);
  EXPECT_NE(list.out.find("whole number, default 20000, range 1 to 1000000"), std::string::npos);
  EXPECT_NE(list.out.find("one of \"rigid\", \"handle\", default \"handle\""), std::string::npos);
  // Shape keys, and each evaluator's declared thread safety.
  EXPECT_NE(list.out.find("cables = 3 to 64  the number of cables (required)"), std::string::npos);
  EXPECT_NE(list.out.find("parameters (for cables = 3):"), std::string::npos);
  std::size_t declared = 0;
  std::istringstream again(list.out);
  for (std::string line; std::getline(again, line);) declared += line == "    thread safety: full";
  EXPECT_EQ(declared, rehabopt::EvaluatorRegistry().size());
  for (const char* sub : {"", "run ", "check ", "list "}) {
    const Result help = Run(std::string(sub) + "--help");
    EXPECT_EQ(help.exit_code, 0) << sub;
    EXPECT_NE(help.out.find("Usage"), std::string::npos) << sub;
  }
  const Result version = Run("--version");
  EXPECT_EQ(version.exit_code, 0);
  EXPECT_NE(version.out.find("rehabopt 0."), std::string::npos);
}

// `check` takes several files and reports each (a bad one does not hide the others' verdicts);
// --resolved prints the study as it would run, which loads again as a study.
// A solver's old key `samples` (now `designs`) still runs, with a warning at its line.
TEST_F(Cli, AnOutdatedKeyIsAWarningAtItsLine) {
  const std::string text = rehabopt_test::Slurp(Study("cable_planar_4.toml"));
  const auto at = text.find("designs = 8");
  ASSERT_NE(at, std::string::npos);
  const int line = static_cast<int>(std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(at), '\n')) + 1;
  const std::string old = Write("old.toml", std::string(text).replace(at, 7, "samples"));
  const Result r = Run("check " + old);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("warning: " + old + ":" + std::to_string(line) + ":1: [[solver]] #2: 'samples' is now 'designs'"),
            std::string::npos)
      << r.err;
  const Result resolved = Run("check --resolved " + old);
  EXPECT_NE(resolved.out.find("designs = 8\n"), std::string::npos);
}

TEST_F(Cli, CheckTakesSeveralFilesAndPrintsTheResolvedStudy) {
  const std::string bad = Write("bad.toml", "[study]\nname = \"x\"\n[problem]\nkind = \"nope\"\n");
  const Result r = Run("check " + Study("exo_gh_paper.toml") + " " + bad + " " + Study("cable_paper.toml"));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.out.find("exo_gh_paper.toml: ok"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("cable_paper.toml: ok"), std::string::npos) << r.out;
  EXPECT_NE(r.err.find("bad.toml:4:"), std::string::npos) << r.err;
  const Result resolved = Run("check --resolved " + Study("exo_gh_target.toml"));
  ASSERT_EQ(resolved.exit_code, 0) << resolved.err;
  EXPECT_NE(resolved.out.find("initial = 30.0"), std::string::npos) << resolved.out;
  EXPECT_NE(resolved.out.find("xtol_rel = "), std::string::npos) << resolved.out;  // a default, filled in
  EXPECT_EQ(Exit("check " + Write("again.toml", resolved.out)), 0) << LastErr();
}

TEST_F(Cli, AMistypedCommandNamesTheNearest) {
  for (const auto& [typed, meant] : {std::pair{"rn", "run"}, {"chek", "check"}, {"bacth", "batch"}, {"lsit", "list"}}) {
    const Result r = Run(std::string(typed) + " x.toml");
    EXPECT_EQ(r.exit_code, 2) << typed;
    EXPECT_NE(r.err.find(std::string("unknown command '") + typed + "'; did you mean '" + meant + "'?"), std::string::npos)
        << r.err;
  }
  const Result far = Run("optimise x.toml");
  EXPECT_EQ(far.exit_code, 2);
  EXPECT_EQ(far.err.find("did you mean"), std::string::npos) << far.err;
}

TEST_F(Cli, BadInputExitsWith2AndWritesNothing) {
  const std::string bad = Write("bad.toml", "[study]\nname = \"x\"\n[problem\nkind = 1\n");
  const Result r = Run("run " + bad + " --output-dir " + results().string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find(bad + ":3:"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(results()));
  EXPECT_EQ(Run("check " + bad).exit_code, 2);
  EXPECT_EQ(Run("run").exit_code, 2);
  EXPECT_EQ(Run("frobnicate").exit_code, 2);
  EXPECT_EQ(Run("run " + Study("exo_gh_paper.toml") + " --threads 0").exit_code, 2);
  EXPECT_EQ(Run("run " + Study("exo_gh_paper.toml") + " --format xml").exit_code, 2);
  EXPECT_EQ(Run("run /nonexistent.toml").exit_code, 2);
}

// Exit code 3 (a back-end left out of the build) is tested on a build without Ipopt and
// Ceres: tests/minimal_build.sh.

TEST_F(Cli, SolverFailureExitsWith4AndKeepsTheRecord) {
  // Without "skip", the degenerate node (90, 0) deg stops the grid.
  std::string text = Slurp(Study("exo_gh_paper.toml"));
  text.replace(text.find("on_evaluation_failure = \"skip\""), 30, "");
  const Result r = Run("run " + Write("abort.toml", text) + " --format json --output-dir " + results().string());
  EXPECT_EQ(r.exit_code, 4) << r.err;
  const json s = json::parse(r.out);
  EXPECT_EQ(s["runs"][0]["termination"], "evaluation_failed");
  EXPECT_NE(s["runs"][0]["message"].get<std::string>().find("every flexion angle"), std::string::npos);
  const int done = s["runs"][0]["evaluations"];
  EXPECT_EQ(done, 90 * 91 + 1);  // alpha = 90 deg is the last row; beta = 0 its first node
  std::ifstream csv(fs::path(s["study"]["results_dir"].get<std::string>()) / "evaluations.csv");
  int lines = 0;
  for (std::string line; std::getline(csv, line);) ++lines;
  EXPECT_EQ(lines, 1 + done);
}

TEST_F(Cli, SeedOverrideIsRecorded) {
  const Result r = Run("run " + Study("exo_gh_paper.toml") + " --seed 7 --format json --output-dir " + results().string());
  ASSERT_EQ(r.exit_code, 0);
  const json s = json::parse(r.out);
  EXPECT_EQ(s["study"]["seed"], 7);
  EXPECT_NE(Slurp(fs::path(s["study"]["results_dir"].get<std::string>()) / "study.resolved.toml").find("seed = 7"),
            std::string::npos);
}

}  // namespace
