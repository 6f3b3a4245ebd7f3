// The cable robot's evaluators, analyses and shipped studies: the paper's Fig. 6 peaks,
// the choice of b that the figures support, the paper's test against wrench closure,
// thread-count determinism of the Monte Carlo, and the design study end to end.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <tbb/global_control.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "engine/study.hpp"
#include "evaluators/analysis.hpp"
#include "evaluators/registry.hpp"

namespace rehabopt {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;

std::vector<double> PaperRobot(double b_mm = 1000.0) { return {1.0, b_mm * 1e-3, 0.1, 0.25, 10.0, 500.0}; }

std::map<std::string, double> Values(const AnalysisOutput& out) {
  return {out.values.begin(), out.values.end()};
}

AnalysisOutput RunAnalysis(const std::string& kind, const std::vector<double>& params, Settings overrides = {}) {
  const AnalysisSpec* spec = FindAnalysis(kind);
  EXPECT_NE(spec, nullptr);
  Settings s;
  for (const auto& ss : spec->settings) s[ss.name] = ss.default_value;
  for (auto& [k, v] : overrides) s[k] = v;
  return spec->Make(s)->Run(params);
}

// Fig. 6: "the largest cable speed and acceleration are 250 and 1250" (read off the
// figure, so +-10 %). b = 1000 mm meets both; the printed b = 10000 mm misses the speed.
TEST(CableStudies, GaitPeaksReproduceFigure6AndSupportB1000) {
  const auto v1000 = Values(RunAnalysis("cable_robot.gait", PaperRobot(1000)));
  EXPECT_NEAR(v1000.at("peak_speed_mm_s"), 250.0, 25.0);
  EXPECT_NEAR(v1000.at("peak_acceleration_mm_s2"), 1250.0, 125.0);
  const auto v10000 = Values(RunAnalysis("cable_robot.gait", PaperRobot(10000)));
  EXPECT_GT(std::abs(v10000.at("peak_speed_mm_s") - 250.0), 25.0);
  EXPECT_LT(std::abs(v1000.at("peak_speed_mm_s") - 250.0), std::abs(v10000.at("peak_speed_mm_s") - 250.0));
  EXPECT_LT(std::abs(v1000.at("peak_acceleration_mm_s2") - 1250.0),
            std::abs(v10000.at("peak_acceleration_mm_s2") - 1250.0));
  // The robot's symmetry: cables 1 and 4, 2 and 3 share their peaks (Fig. 6's antisymmetry).
  EXPECT_NEAR(v1000.at("peak_speed_cable1_mm_s"), v1000.at("peak_speed_cable4_mm_s"), 1e-9);
  EXPECT_NEAR(v1000.at("peak_speed_cable2_mm_s"), v1000.at("peak_speed_cable3_mm_s"), 1e-9);
}

TEST(CableStudies, GaitTableIsConsistentWithItself) {
  const AnalysisOutput out = RunAnalysis("cable_robot.gait", PaperRobot(), {{"samples", {2000}}});
  const AnalysisTable& t = out.tables.at(0);
  ASSERT_EQ(t.columns[4], "l1_mm");
  ASSERT_EQ(t.columns[8], "v1_mm_s");
  // Central differences of the tabulated lengths against the tabulated speeds.
  for (std::size_t k = 1; k + 1 < t.rows.size(); ++k) {
    const double dt = t.rows[k + 1][0] - t.rows[k - 1][0];
    for (int i = 0; i < 4; ++i) {
      EXPECT_NEAR((t.rows[k + 1][4 + i] - t.rows[k - 1][4 + i]) / dt, t.rows[k][8 + i], 0.05) << k;
    }
  }
  // The tensions balance the inertial wrench within the limits: the margin is positive.
  EXPECT_GT(Values(out).at("tension_margin_N"), 0.0);
  EXPECT_GE(Values(out).at("lowest_tension_N"), 10.0 - 1e-9);
}

TEST(CableStudies, PaperTestAgainstWrenchClosure) {
  const AnalysisOutput out = RunAnalysis("cable_robot.workspace", PaperRobot());
  const auto v = Values(out);
  // At theta = 0 the paper's test is stricter than closure: every point it accepts has
  // closure, and it misses a large part of the closure workspace.
  for (const AnalysisTable& t : out.tables) {
    if (t.name != "slice_0deg") continue;
    for (const auto& row : t.rows) EXPECT_FALSE(row[2] == 1 && row[3] == 0) << "paper without closure at theta = 0";
  }
  EXPECT_EQ(v.at("slice_0deg_paper_without_closure_area_m2"), 0.0);
  EXPECT_GT(v.at("slice_0deg_closure_without_paper_area_m2"), 0.3 * v.at("slice_0deg_closure_area_m2"));
  // Turned, it also accepts poses without closure: there its answer is unsafe.
  EXPECT_GT(v.at("slice_15deg_paper_without_closure_area_m2"), 0.0);
  for (const char* slice : {"slice_0deg", "slice_5deg", "slice_15deg"}) {
    const std::string s = slice;
    EXPECT_NEAR(v.at(s + "_disagreement_area_m2"),
                v.at(s + "_paper_without_closure_area_m2") + v.at(s + "_closure_without_paper_area_m2"), 1e-12);
  }
  // Larger orientations shrink the workspace (the paper's section 4.1, point 2).
  EXPECT_GT(v.at("slice_0deg_paper_area_m2"), v.at("slice_5deg_paper_area_m2"));
  EXPECT_GT(v.at("slice_5deg_paper_area_m2"), v.at("slice_15deg_paper_area_m2"));
  // Within |theta| <= 5 deg the paper's workspace spans about 1 m in x (the paper: a
  // hexagon of about 600 mm, which we read as its side; see docs/cable-robot.md).
  EXPECT_GT(v.at("total_m5_5deg_paper_x_extent_mm"), 900.0);
  EXPECT_LT(v.at("total_m5_5deg_paper_x_extent_mm"), 1250.0);
  // The Monte-Carlo areas of the paper's test agree with its exact region (a polygon)
  // within 4 standard errors.
  for (const char* region : {"slice_0deg", "slice_5deg", "slice_15deg", "total_m5_5deg"}) {
    const std::string r = region;
    EXPECT_NEAR(v.at(r + "_paper_area_m2"), v.at(r + "_paper_exact_area_m2"), 4 * v.at(r + "_paper_area_se_m2")) << r;
  }
}

TEST(CableStudies, MonteCarloIsTheSameForAnyThreadCount) {
  const EvaluatorSpec* spec = FindEvaluator("workspace_area");
  const auto e = spec->Make(spec->Defaults());
  const std::vector<double> p = PaperRobot();
  std::vector<double> one(e->num_outputs()), two(e->num_outputs()), eight(e->num_outputs());
  {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, 1);
    ASSERT_TRUE(e->Eval(p, one).ok());
  }
  {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, 2);
    ASSERT_TRUE(e->Eval(p, two).ok());
  }
  {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, 8);
    ASSERT_TRUE(e->Eval(p, eight).ok());
  }
  EXPECT_EQ(one, two);
  EXPECT_EQ(one, eight);
}

TEST(CableStudies, MonteCarloAreaConvergesWithinItsStandardError) {
  const EvaluatorSpec* spec = FindEvaluator("workspace_area");
  Settings s = spec->Defaults();
  s["samples"] = {200000};
  std::vector<double> fine(8), coarse(8);
  ASSERT_TRUE(spec->Make(s)->Eval(PaperRobot(), fine).ok());
  for (int seed = 2; seed < 6; ++seed) {
    s["samples"] = {4000};
    s["seed"] = {static_cast<double>(seed)};
    ASSERT_TRUE(spec->Make(s)->Eval(PaperRobot(), coarse).ok());
    for (int k = 0; k < 4; ++k) EXPECT_NEAR(coarse[k], fine[k], 4 * coarse[4 + k] + 4 * fine[4 + k]) << k;
  }
}

TEST(CableStudies, TensionFeasibilityReportsWhereThePlatformLeavesTheFrame) {
  const EvaluatorSpec* spec = FindEvaluator("tension_feasibility");
  const auto e = spec->Make(spec->Defaults());
  std::vector<double> out(3);
  ASSERT_TRUE(e->Eval(PaperRobot(), out).ok());
  EXPECT_GT(out[0], 0.0);
  EXPECT_EQ(out[0], std::min(out[1], out[2]));
  // A frame barely wider than the platform: the required region takes it outside.
  const EvalStatus st = e->Eval(std::vector<double>{0.105, 1.0, 0.1, 0.25, 10, 500}, out);
  EXPECT_FALSE(st.ok());
  EXPECT_NE(st.message.find("leaves the frame at pose"), std::string::npos) << st.message;
  // t_min > t_max is no robot at all.
  const EvalStatus bad = e->Eval(std::vector<double>{1, 1, 0.1, 0.25, 600, 500}, out);
  EXPECT_FALSE(bad.ok());
  EXPECT_NE(bad.message.find("t_min <= t_max"), std::string::npos) << bad.message;
}

TEST(CableStudies, AnalysisStudiesAreCheckedLikeTheOthers) {
  const std::string base = R"([study]
name = "c"
[problem]
kind = "cable_robot.planar_rectangle"
a_mm = 1000.0
b_mm = 1000.0
e_mm = 100.0
f_mm = 250.0
t_min_N = 10.0
t_max_N = 500.0
[[analysis]]
kind = "cable_robot.gait"
)";
  EXPECT_EQ(ParseStudy(base, "c.toml").analyses.size(), 1u);
  auto errors = [](const std::string& text) {
    try {
      ParseStudy(text, "c.toml");
      return std::string();
    } catch (const StudyError& e) {
      return std::string(e.what());
    }
  };
  EXPECT_NE(errors(base + "[objective]\nevaluator = \"cable_geometry\"\noutput = \"footprint_m2\"\nsense = \"minimize\"\n")
                .find("'objective' needs design variables"),
            std::string::npos);
  EXPECT_NE(errors(base + "[[analysis]]\nkind = \"cable_robot.dance\"\n").find("unknown analysis 'cable_robot.dance'"),
            std::string::npos);
  std::string swapped = base;
  swapped.replace(swapped.find("t_min_N = 10.0"), 14, "t_min_N = 900.0");
  EXPECT_NE(errors(swapped).find("c.toml:3:1: cable_robot.planar_rectangle: tension limits must satisfy"), std::string::npos)
      << errors(swapped);
  std::string bad_setting = base + "samples = 1\n";
  EXPECT_NE(errors(bad_setting).find("samples must be a whole number from 2 to 1000000, got 1"), std::string::npos) << errors(bad_setting);
}

// The shipped cable studies through the CLI.
struct CliRun {
  int code;
  json summary;
  fs::path dir;
};

CliRun RunCli(const std::string& study, const std::string& extra, const fs::path& out) {
  const std::string cmd = std::string(REHABOPT_CLI) + " run " + REHABOPT_SOURCE_DIR + "/studies/" + study +
                          " --format json --output-dir " + out.string() + " " + extra + " > " + (out / "stdout").string() +
                          " 2>/dev/null";
  fs::create_directories(out);
  const int status = std::system(cmd.c_str());
  std::ifstream in(out / "stdout");
  std::stringstream text;
  text << in.rdbuf();
  CliRun r{WIFEXITED(status) ? WEXITSTATUS(status) : -1, json::parse(text.str(), nullptr, false), {}};
  if (r.summary.is_object()) r.dir = r.summary["study"]["results_dir"].get<std::string>();
  return r;
}

TEST(CableStudies, PaperStudyWritesEveryTableAndIsThreadIndependent) {
  const fs::path out = fs::temp_directory_path() / ("rehabopt_cable_" + std::to_string(::getpid()));
  const CliRun one = RunCli("cable_paper.toml", "--threads 1", out / "one");
  const CliRun two = RunCli("cable_paper.toml", "--threads 2", out / "two");
  ASSERT_EQ(one.code, 0);
  ASSERT_EQ(two.code, 0);
  ASSERT_EQ(one.summary["analyses"].size(), 3u);
  for (std::size_t k = 0; k < 3; ++k) {
    EXPECT_EQ(one.summary["analyses"][k]["values"], two.summary["analyses"][k]["values"]) << k;
    for (const json& f : one.summary["analyses"][k]["files"]) {
      EXPECT_TRUE(fs::exists(one.dir / f.get<std::string>())) << f;
      std::ifstream a(one.dir / f.get<std::string>()), b(two.dir / f.get<std::string>());
      std::stringstream sa, sb;
      sa << a.rdbuf();
      sb << b.rdbuf();
      EXPECT_EQ(sa.str(), sb.str()) << f;
      EXPECT_EQ(sa.str().find("nan"), std::string::npos) << f;
    }
  }
  fs::remove_all(out);
}

// Two analyses of one kind keep their own tables: "<kind>#2" writes analysis_<kind>_2_...
TEST(CableStudies, AnalysesOfOneKindWriteTheirOwnTables) {
  const fs::path out = fs::temp_directory_path() / ("rehabopt_same_kind_" + std::to_string(::getpid()));
  fs::create_directories(out);
  std::ofstream(out / "twice.toml") << R"([study]
name = "twice"
[problem]
kind = "cable_robot.planar_rectangle"
a_mm = 1000.0
b_mm = 1000.0
e_mm = 100.0
f_mm = 250.0
t_min_N = 10.0
t_max_N = 500.0
[[analysis]]
kind = "cable_robot.orientation_range"
nodes = 5
theta_limit_deg = 10.0
[[analysis]]
kind = "cable_robot.orientation_range"
nodes = 5
theta_limit_deg = 45.0
)";
  const std::string cmd = std::string(REHABOPT_CLI) + " run " + (out / "twice.toml").string() + " --format json --results-dir " +
                          (out / "r").string() + " > " + (out / "stdout").string() + " 2>/dev/null";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  std::ifstream in(out / "stdout");
  const json summary = json::parse(in);
  ASSERT_EQ(summary["analyses"].size(), 2u);
  EXPECT_EQ(summary["analyses"][0]["name"], "cable_robot.orientation_range");
  EXPECT_EQ(summary["analyses"][1]["name"], "cable_robot.orientation_range#2");
  const std::string first = summary["analyses"][0]["files"][0], second = summary["analyses"][1]["files"][0];
  EXPECT_NE(first, second);
  auto slurp = [&](const std::string& f) {
    std::ifstream t(out / "r" / f);
    return std::string(std::istreambuf_iterator<char>(t), {});
  };
  // Each file is its own analysis: the scan to 10 deg finds narrower ranges than the one to 45 deg.
  EXPECT_NE(slurp(first), slurp(second));
  EXPECT_NE(slurp(first).find("paper_min_deg"), std::string::npos);
  EXPECT_NE(summary["analyses"][0]["values"], summary["analyses"][1]["values"]);
  fs::remove_all(out);
}

TEST(CableStudies, OptimalStudyShrinksTheFrameAndKeepsTheMargin) {
  const fs::path out = fs::temp_directory_path() / ("rehabopt_cable_opt_" + std::to_string(::getpid()));
  const CliRun r = RunCli("cable_optimal.toml", "", out);
  ASSERT_EQ(r.code, 0);
  double paper_footprint = 0;
  for (const json& p : r.summary["points"]) {
    if (p.value("reference", false)) paper_footprint = p["metrics"]["cable_geometry.footprint_m2"];
  }
  EXPECT_NEAR(paper_footprint, 4.0, 1e-12);
  for (const char* backend : {"nlopt:LN_COBYLA best", "ipopt best"}) {
    const json* best = nullptr;
    for (const json& p : r.summary["points"]) {
      if (p["label"] == backend) best = &p;
    }
    ASSERT_NE(best, nullptr) << backend;
    EXPECT_TRUE((*best)["feasible"].get<bool>()) << backend;
    EXPECT_GE((*best)["metrics"]["tension_feasibility.margin_N"].get<double>(), 90.0 - 1e-6) << backend;
    EXPECT_LT((*best)["objective"].get<double>(), 0.25 * paper_footprint) << backend;
  }
  // The gait analysis ran at the paper's design and at every optimum.
  EXPECT_EQ(r.summary["analyses"].size(), 4u);
  fs::remove_all(out);
}

}  // namespace
}  // namespace rehabopt
