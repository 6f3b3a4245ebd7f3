// The typed run summary (engine/run_summary.hpp): what a run builds is what summary.json
// holds, read back without loss (every optional part used by one run or another), the
// Markdown rendered from the read-back value is the run's summary.md, and a damaged
// summary is refused with its file and key. tests/summary_round_trip.cpp checks the same
// on every shipped study (in Reports.RenderInHeadlessChromium).
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <cmath>
#include <fstream>
#include <numbers>
#include <sstream>

#include "engine/batch.hpp"
#include "engine/files.hpp"
#include "engine/run.hpp"
#include "engine/study.hpp"
#include "evaluators/registry.hpp"
#include "study_text.hpp"

namespace rehabopt {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;

// A grid (its feasible region), a multi-start (distinct optima and starts), a derived
// parameter, the reference with its dominance and an analysis at every reported design.
constexpr const char* kEveryPart = R"([study]
name = "every_part"
seed = 3
[problem]
kind = "cable_robot.planar_rectangle"
t_min_N = 10.0
t_max_N = 500.0
e_mm = 100.0
f_mm = "2.5 * e_mm"
[[design]]
name = "a_mm"
lower = 600.0
upper = 1200.0
initial = 1000.0
grid_step = 200.0
[[design]]
name = "b_mm"
lower = 600.0
upper = 1200.0
initial = 1000.0
grid_step = 200.0
[objective]
evaluator = "cable_geometry"
output = "footprint_m2"
sense = "minimize"
[[constraint]]
evaluator = "tension_feasibility"
output = "margin_N"
lower = 60.0
region_nodes = 3
[[solver]]
backend = "grid"
[[solver]]
backend = "multistart"
local = "nlopt:LN_COBYLA"
starts = "sobol"
designs = 3
max_evaluations = 600
[reference]
label = "paper"
a_mm = 1000.0
b_mm = 1000.0
[comparison]
minimize = ["cable_geometry.footprint_m2"]
maximize = ["tension_feasibility.margin_N"]
[[analysis]]
kind = "cable_robot.orientation_range"
)";

// Two objectives: the Pareto front and the front members that dominate the reference.
constexpr const char* kTwoObjectives = R"([study]
name = "two_objectives"
[problem]
kind = "cable_robot.planar_rectangle"
t_min_N = 10.0
t_max_N = 500.0
b_mm = "a_mm"
e_mm = 100.0
f_mm = 250.0
[[design]]
name = "a_mm"
lower = 600.0
upper = 1200.0
grid_step = 100.0
[[objective]]
evaluator = "cable_geometry"
output = "footprint_m2"
sense = "minimize"
[[objective]]
evaluator = "tension_feasibility"
output = "margin_N"
sense = "maximize"
region_nodes = 3
[[solver]]
backend = "grid"
[reference]
label = "paper"
a_mm = 1000.0
[comparison]
minimize = ["cable_geometry.footprint_m2"]
)";

std::string Slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

class RunSummaryTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("rehabopt_summary_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  StudyOutcome Run(const char* text, const std::string& name) {
    RunOptions options;
    options.results_dir = dir_ / name;
    options.threads = 2;
    return RunStudy(ParseStudy(text, name + ".toml"), options);
  }
  fs::path dir_;
};

// The run's value, its file and the value read back from the file agree.
void ExpectRoundTrip(const StudyOutcome& outcome) {
  const fs::path file = outcome.results_dir / "summary.json";
  const json written = ReadJsonFile(file);
  EXPECT_EQ(ToJson(outcome.summary), written);
  const RunSummary read = ReadRunSummary(file);
  EXPECT_EQ(ToJson(read), written);
  EXPECT_EQ(SummaryMarkdown(read), Slurp(outcome.results_dir / "summary.md"));
  EXPECT_EQ(SummaryText(read), SummaryText(outcome.summary));
}

TEST_F(RunSummaryTest, EveryPartOfARunReadsBackAsWritten) {
  const StudyOutcome outcome = Run(kEveryPart, "every_part");
  ASSERT_EQ(outcome.exit_code, kExitOk) << SummaryText(outcome.summary);
  const RunSummary& s = outcome.summary;
  // The parts this study must have, so that the round trip covers them.
  ASSERT_EQ(s.runs.size(), 2u);
  ASSERT_TRUE(s.runs[0].feasible_region);
  EXPECT_EQ(s.runs[0].feasible_region->nodes, 16);  // 4 x 4 grid
  ASSERT_TRUE(s.runs[0].feasible_region->measure);
  EXPECT_TRUE(s.runs[1].multistart);
  EXPECT_EQ(s.runs[1].starts.size(), 3u);
  EXPECT_FALSE(s.runs[1].distinct_optima.empty());
  ASSERT_EQ(s.derived_parameters.size(), 1u);
  EXPECT_EQ(s.derived_parameters[0].expression, "2.5 * e_mm");
  ASSERT_NE(s.Reference(), nullptr);
  EXPECT_DOUBLE_EQ(s.Reference()->derived.at("f_mm"), 250.0);
  ASSERT_TRUE(s.reference_dominance);
  EXPECT_EQ(s.reference_dominance->metrics.size(), 2u);
  ASSERT_TRUE(s.record);
  EXPECT_EQ(s.analyses.size(), 3u);  // the reference and both runs' bests
  // Each metric with its quantity and the unit its name ends in.
  bool margin = false;
  for (const SummaryMetric& m : s.metrics) {
    if (m.name == "tension_feasibility.margin_N") margin = m.quantity == "force" && m.unit == "N";
  }
  EXPECT_TRUE(margin);
  ExpectRoundTrip(outcome);
}

// [verification]: each run's best and the reference again with the Monte-Carlo samples
// multiplied and the seed moved: the same numbers as the evaluator made directly with those
// settings at those designs; the best and the reference of the summary stay the search's.
TEST_F(RunSummaryTest, AVerificationEvaluatesTheBestAndTheReferenceAgainOnMoreSamples) {
  const std::string text = "[study]\nname = \"verified\"\n" + study_text::kArmProblem + R"([[design]]
name = "alpha_deg"
lower = 0.0
upper = 30.0
grid_step = 30.0
[objective]
evaluator = "compatibility"
output = "fraction"
sense = "maximize"
samples = 2000
seed = 4
[solver]
backend = "grid"
[reference]
label = "paper"
alpha_deg = 30.0
[verification]
samples_factor = 3
seed_offset = 5
)";
  const StudyOutcome outcome = Run(text.c_str(), "verified");
  ASSERT_EQ(outcome.exit_code, kExitOk) << SummaryText(outcome.summary);
  const RunSummary& s = outcome.summary;
  ASSERT_EQ(s.points.size(), 4u);  // grid best, reference, then both again
  EXPECT_EQ(s.points[2].label, "grid best at 3x samples");
  EXPECT_EQ(s.points[3].label, "paper at 3x samples");
  EXPECT_EQ(s.points[2].samples_factor, 3);
  EXPECT_TRUE(s.points[3].reference);
  EXPECT_EQ(s.BestFeasible(), &s.points[0]);
  EXPECT_EQ(s.Reference(), &s.points[1]);
  const EvaluatorSpec* spec = FindEvaluator("compatibility");
  Settings settings = spec->Defaults();
  settings["samples"] = {6000};
  settings["seed"] = {9};
  const auto direct = spec->Make(settings);
  const Study study = ParseStudy(text, "verified.toml");
  for (std::size_t k : {std::size_t{2}, std::size_t{3}}) {
    std::vector<double> params;
    const double alpha = s.points[k].design.at("alpha_deg") * std::numbers::pi / 180;
    ASSERT_EQ(ParametersAt(study, std::vector<double>{alpha}, params), "");
    std::vector<double> out(direct->num_outputs());
    ASSERT_TRUE(direct->Eval(params, out).ok());
    EXPECT_DOUBLE_EQ(s.points[k].metrics.at("compatibility.fraction"), out[0]) << k;
    EXPECT_DOUBLE_EQ(s.points[k].metrics.at("compatibility.standard_error"), out[1]) << k;
    EXPECT_NEAR(out[1], std::sqrt(out[0] * (1 - out[0]) / 6000), 1e-15);
  }
  // Other samples than the search's: the same design gives another estimate.
  EXPECT_NE(s.points[3].metrics.at("compatibility.fraction"), s.points[1].metrics.at("compatibility.fraction"));
  ExpectRoundTrip(outcome);
}

TEST_F(RunSummaryTest, AParetoStudyReadsBackAsWritten) {
  const StudyOutcome outcome = Run(kTwoObjectives, "two_objectives");
  ASSERT_EQ(outcome.exit_code, kExitOk) << SummaryText(outcome.summary);
  ASSERT_TRUE(outcome.summary.pareto);
  EXPECT_FALSE(outcome.summary.pareto->front.empty());
  EXPECT_TRUE(outcome.summary.runs[0].pareto_front_size);
  ASSERT_TRUE(outcome.summary.reference_dominance);
  EXPECT_TRUE(outcome.summary.reference_dominance->dominating_front_points);
  ExpectRoundTrip(outcome);
}

// The GH joint's two objectives have a closed-form front. |det J(0)| = m = cos(alpha) cos(beta),
// and the singular flexion angle z = 180 deg - atan(m / sin(beta)); at a given m, z is largest
// at alpha = 0, sin(beta) = sqrt(1 - m^2), z = 180 deg - asin(m). The margin is the distance of
// the nearest zero (z or z - 180 deg) to [0, 135] deg: min(45 deg - asin(m), asin(m)), largest,
// 22.5 deg, at m = sin(22.5 deg). The front: margin = 45 deg - asin(m) for m from sin(22.5 deg)
// to sin(45 deg) (mu_max >= 0.85 holds on it). Each reported member's distance to that curve,
// objectives normalised by the front's extent (0.324 in m, 22.5 deg): the front of a 5-degree
// grid and an epsilon-constraint sweep keeps members 0.043 off it along the margin's ridge at
// 22.5 deg (a kink: the sweep's last level sits on it); polishing its 11 members halves that
// (0.021 measured): every member within 0.025.
double WorstDistanceToTheGhFront(const ParetoSummary& p) {
  const double m0 = std::sin(std::numbers::pi / 8), m1 = std::sin(std::numbers::pi / 4);
  double worst = 0;
  for (const FrontMember& f : p.front) {
    const double m = f.objectives.at("manipulability.min_abs_det"), g = f.objectives.at("singular_flexion_angle.margin_deg");
    double d = INFINITY;
    for (int i = 0; i <= 20000; ++i) {
      const double mc = m0 + (m1 - m0) * i / 20000;
      d = std::min(d, std::hypot((m - mc) / (m1 - m0), (g - (45 - std::asin(mc) * 180 / std::numbers::pi)) / 22.5));
    }
    worst = std::max(worst, d);
  }
  return worst;
}

TEST_F(RunSummaryTest, PolishingBringsTheFrontOntoTheClosedForm) {
  const std::string study = R"([study]
name = "gh_front"
[problem]
kind = "exoskeleton.gh_joint"
[[design]]
name = "alpha_deg"
lower = 0.0
upper = 90.0
initial = 30.0
grid_step = 5.0
[[design]]
name = "beta_deg"
lower = 0.0
upper = 90.0
initial = 45.0
grid_step = 5.0
[[objective]]
evaluator = "manipulability"
output = "min_abs_det"
sense = "maximize"
flexion_deg = [0.0, 0.0]
[[objective]]
evaluator = "singular_flexion_angle"
output = "margin_deg"
sense = "maximize"
motion_range_deg = [0.0, 135.0]
[[constraint]]
evaluator = "manipulability"
output = "mu_max"
lower = 0.85
flexion_deg = [0.0, 135.0]
[[constraint]]
evaluator = "singular_flexion_angle"
output = "margin_deg"
lower = 0.0
motion_range_deg = [0.0, 135.0]
[[solver]]
backend = "nlopt:LN_COBYLA"
xtol_rel = 1e-10
max_evaluations = 2000
[[solver]]
backend = "grid"
on_evaluation_failure = "skip"
[pareto]
method = "epsilon_constraint"
points = 11
)";
  const StudyOutcome raw = Run((study + "polish_points = 0\n").c_str(), "gh_front_raw");
  const StudyOutcome polished = Run(study.c_str(), "gh_front_polished");
  ASSERT_TRUE(raw.summary.pareto && polished.summary.pareto);
  EXPECT_GT(WorstDistanceToTheGhFront(*raw.summary.pareto), 0.04);
  EXPECT_LT(WorstDistanceToTheGhFront(*polished.summary.pareto), 0.025);
  ASSERT_EQ(polished.summary.runs.size(), 3u);
  EXPECT_EQ(polished.summary.runs[2].backend, "polish:nlopt:LN_COBYLA");
  EXPECT_EQ(polished.summary.runs[2].message, "11 front members polished");
  ASSERT_TRUE(polished.summary.pareto->hypervolume);
  EXPECT_EQ(polished.summary.pareto->hypervolume->runs.size(), 3u);
  ExpectRoundTrip(polished);
}

TEST_F(RunSummaryTest, ADamagedSummaryNamesItsFileAndKey) {
  const StudyOutcome outcome = Run(kTwoObjectives, "damaged");
  const json written = ToJson(outcome.summary);
  auto error = [](const json& j) {
    try {
      RunSummaryFromJson(j, "x/summary.json");
    } catch (const RecordError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  json missing = written;
  missing["runs"][0].erase("evaluations");
  EXPECT_EQ(error(missing).rfind("x/summary.json: 'runs/0/evaluations' is missing", 0), 0u) << error(missing);
  json wrong = written;
  wrong["points"][0]["design"]["a_mm"] = "wide";
  EXPECT_EQ(error(wrong).rfind("x/summary.json: 'points/0/design/a_mm' is not a number", 0), 0u) << error(wrong);
  json sense = written;
  sense["objective"]["sense"] = "maximise";
  EXPECT_NE(error(sense).find("'objective/sense' is 'maximise', not maximize or minimize"), std::string::npos);
  EXPECT_NE(error(json::array()).find("'/' is not an object"), std::string::npos);
}

TEST(BatchManifest, ReadsBackAsWritten) {
  BatchManifest m;
  m.created_utc = "20261218T000000Z";
  m.jobs = 2;
  m.threads_per_study = 1;
  m.cores = 2;
  m.ranks = 3;
  m.seed = 9223372036854775807ULL;
  m.entries.push_back({"/s/a.toml", -1, "a", "runs/a", {{"/s/a.toml", "12:00000000deadbeef"}}, 0, 1.5, "node-1", 2, {}});
  m.entries.push_back({"/s/b.toml", 1, "b.x-2", "runs/b.x-2", {}, {}, {}, {}, {}, {}});
  BatchResult& r = m.entries[0].result.emplace();
  r.objective = {"cable_geometry.footprint_m2", false};
  r.sweep["b_mm"] = {{800.0}, false};
  r.sweep["solver.designs"] = {{64.0}, true};
  r.sweep["load_N"] = {{50.0, 100.0}, false};
  r.evaluations = 12;
  SummaryPoint best;
  best.label = "grid best";
  best.design["a_mm"] = 800;
  best.objective = 0.5;
  best.violation = 0;
  best.feasible = true;
  best.metrics["cable_geometry.footprint_m2"] = 0.5;
  r.best = best;
  const json j = ToJson(m);
  EXPECT_EQ(BatchManifestFromJson(j, "batch.json"), m);
  EXPECT_EQ(j["entries"][0]["result"]["sweep"]["solver.designs"], 64);
  EXPECT_EQ(BatchTable(BatchManifestFromJson(j, "batch.json"), true), BatchTable(m, true));
  json bad = j;
  bad["entries"][1].erase("results_dir");
  EXPECT_THROW(BatchManifestFromJson(bad, "batch.json"), RecordError);
  // A resume trusts no path of a manifest: results folders are runs/<name> of the batch folder.
  for (const auto& [name, dir] : std::vector<std::pair<std::string, std::string>>{
           {"a", "/etc"}, {"a", "runs/../../a"}, {"a", "runs/b"}, {"..", "runs/.."}, {"x/y", "runs/x/y"}, {"", "runs/"}}) {
    json hostile = j;
    hostile["entries"][0]["name"] = name;
    hostile["entries"][0]["results_dir"] = dir;
    EXPECT_THROW(BatchManifestFromJson(hostile, "batch.json"), RecordError) << name << " " << dir;
  }
}

}  // namespace
}  // namespace rehabopt
