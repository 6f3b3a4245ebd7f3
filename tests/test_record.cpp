// The durable record end to end: a run killed (SIGKILL) or interrupted (SIGINT) mid-way
// and resumed ends with the record of an uninterrupted run; export; the cache's key.
#include <gtest/gtest.h>

#include <signal.h>
#include <sqlite3.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <thread>

#include "cli_fixture.hpp"
#include "engine/record.hpp"
#include "engine/study_problem.hpp"

namespace rehabopt {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;

// A grid and then COBYLA over the cable robot's frame height b, each evaluation a
// Monte-Carlo workspace (about 20 ms with 400,000 samples): slow enough to be stopped mid-way.
std::string SlowStudy(int samples, const std::string& solvers = R"([[solver]]
backend = "grid"
[[solver]]
backend = "nlopt:LN_COBYLA"
max_evaluations = 40
)") {
  return R"([study]
name = "record_slow"
seed = 7
[problem]
kind = "cable_robot.planar_rectangle"
a_mm = 1000.0
e_mm = 100.0
f_mm = 250.0
t_min_N = 10.0
t_max_N = 500.0
[[design]]
name = "b_mm"
lower = 500.0
upper = 1500.0
initial = 1000.0
grid_step = 25.0
[objective]
evaluator = "workspace_area"
output = "closure_area_m2"
sense = "maximize"
region_theta_deg = [0.0, 0.0]
samples = )" + std::to_string(samples) + "\n" + solvers;
}


class Record : public rehabopt_test::CliTest {
 protected:
  void SetUp() override {
    CliTest::SetUp();
    study_ = Write("slow.toml", SlowStudy(400000));
  }

  // Starts `rehabopt run` into `results`, sends `signal` once `rows` evaluations are
  // recorded, and returns the exit status.
  int RunAndStop(const fs::path& results, int signal, int rows, const std::string& study = "") {
    const pid_t pid = Spawn({"run", study.empty() ? study_ : study, "--threads", "1", "--progress", "off",
                             "--results-dir", results.string()});
    rehabopt_test::WaitForRows(results, rows);
    kill(pid, signal);
    int status = 0;
    waitpid(pid, &status, 0);
    return status;
  }

  // Runs `study` whole and killed (SIGKILL) once `rows` evaluations are recorded, resumes the
  // killed one, and compares: the resumed record is the whole run's.
  void ExpectKilledRunResumes(const std::string& study, int rows, std::size_t runs, const std::string& name);

  std::string study_;
};

void Record::ExpectKilledRunResumes(const std::string& study, int rows, std::size_t runs, const std::string& name) {
  const fs::path whole = dir_ / (name + "_whole"), killed = dir_ / (name + "_killed");
  ASSERT_EQ(Exit("run " + study + " --threads 1 --progress off --results-dir " + whole.string()), 0) << LastErr();
  const int status = RunAndStop(killed, SIGKILL, rows, study);
  ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL) << "the run ended before it was killed";
  EXPECT_FALSE(fs::exists(killed / "summary.json"));
  const int kept = rehabopt_test::CountRows(killed, "evaluations");
  EXPECT_GE(kept, rows);  // every evaluation that had finished is in the record

  ASSERT_EQ(Exit("run --resume " + killed.string() + " --threads 1 --progress off --format json"), 0) << LastErr();
  const json summary = json::parse(LastOut());
  std::ifstream ws(whole / "summary.json");
  const json whole_summary = json::parse(ws);
  // Served: what the killed run had finished, and what any run serves from its own cache
  // (an optimiser asking for a point twice).
  EXPECT_EQ(summary["record"]["served_from_record"].get<int>(),
            kept + whole_summary["record"]["served_from_record"].get<int>());
  EXPECT_EQ(summary["record"]["computed"].get<int>() + kept, whole_summary["record"]["computed"].get<int>());
  // The same history (every solver run, in order, served evaluations included) and the
  // same evaluations, computed in the same order, as the run that was never stopped.
  EXPECT_EQ(rehabopt_test::ComparableRecord(killed, "history"), rehabopt_test::ComparableRecord(whole, "history"));
  EXPECT_EQ(rehabopt_test::ComparableRecord(killed, "evaluations"), rehabopt_test::ComparableRecord(whole, "evaluations"));
  ASSERT_EQ(summary["runs"].size(), runs);
  for (std::size_t k = 0; k < runs; ++k) {
    EXPECT_EQ(summary["runs"][k]["best"]["design"], whole_summary["runs"][k]["best"]["design"]);
    EXPECT_EQ(summary["runs"][k]["evaluations"], whole_summary["runs"][k]["evaluations"]);
  }
}

TEST_F(Record, KilledRunResumesToTheUninterruptedRecord) { ExpectKilledRunResumes(study_, 12, 2, "grid_cobyla"); }

// pagmo: the same seed makes the same populations, so the resumed run asks for the designs
// the killed one had and is served them: CMA-ES one design at a time, the ant colony a
// generation at a time (pagmo's batch evaluator).
TEST_F(Record, KilledPagmoRunResumesToTheUninterruptedRecord) {
  const std::string study = Write("slow_pagmo.toml", SlowStudy(400000, R"([[solver]]
backend = "pagmo:cmaes"
options = { population = 5, generations = 1 }
[[solver]]
backend = "pagmo:gaco"
options = { population = 8, generations = 4, ker = 8 }
)"));
  ExpectKilledRunResumes(study, 26, 2, "pagmo");  // CMA-ES's 10 and two of the colony's 5 batches
}

TEST_F(Record, CtrlCStopsCleanlyAndSaysHowToResume) {
  const fs::path results = dir_ / "interrupted";
  const int status = RunAndStop(results, SIGINT, 5);
  ASSERT_TRUE(WIFEXITED(status)) << "SIGINT must end the run cleanly, not kill it";
  EXPECT_EQ(WEXITSTATUS(status), 130);
  EXPECT_NE(LastErr().find("rehabopt run --resume " + results.string()), std::string::npos) << LastErr();
  std::ifstream in(results / "summary.json");
  const json summary = json::parse(in);
  EXPECT_TRUE(summary["interrupted"].get<bool>());
  EXPECT_EQ(summary["runs"][0]["termination"], "interrupted");
  EXPECT_EQ(summary["runs"].size(), 1u);  // the runs after it were not started
  const int kept = rehabopt_test::CountRows(results, "evaluations");
  EXPECT_GE(kept, 5);
  EXPECT_LT(kept, 41);
  ASSERT_EQ(Exit("run --resume " + results.string() + " --progress off"), 0) << LastErr();
  std::ifstream again(results / "summary.json");
  const json resumed = json::parse(again);
  EXPECT_FALSE(resumed.contains("interrupted"));
  EXPECT_EQ(resumed["runs"][0]["evaluations"], 41);
  EXPECT_EQ(rehabopt_test::CountRows(results, "history"),
            resumed["runs"][0]["evaluations"].get<int>() + resumed["runs"][1]["evaluations"].get<int>());
  EXPECT_GE(resumed["record"]["served_from_record"].get<int>(), kept);
}

TEST_F(Record, ExportWritesTheRecordAsCsvAndJson) {
  std::ofstream(study_) << SlowStudy(2000);
  const fs::path results = dir_ / "r";
  ASSERT_EQ(Exit("run " + study_ + " --progress off --results-dir " + results.string()), 0) << LastErr();
  ASSERT_EQ(Exit("export " + results.string() + " --format json"), 0) << LastErr();
  const json rows = json::parse(LastOut());
  ASSERT_GE(rows.size(), 42u);  // 41 grid nodes and COBYLA's evaluations
  EXPECT_EQ(rows[0]["backend"], "grid");
  EXPECT_EQ(rows[0]["b_mm"], 500.0);
  EXPECT_EQ(rows[40]["b_mm"], 1500.0);
  EXPECT_TRUE(rows[0].contains("workspace_area.closure_area_m2"));
  EXPECT_EQ(rows[0]["objective:workspace_area.closure_area_m2"], rows[0]["workspace_area.closure_area_m2"]);
  // The CSV export is the same table, and what the run left as evaluations.csv.
  const fs::path csv = dir_ / "export.csv";
  ASSERT_EQ(Exit("export " + results.string() + " --format csv --output " + csv.string()), 0) << LastErr();
  std::ifstream a(csv), b(results / "evaluations.csv");
  const std::string exported{std::istreambuf_iterator<char>(a), {}}, left{std::istreambuf_iterator<char>(b), {}};
  EXPECT_EQ(exported, left);
  EXPECT_EQ(static_cast<std::size_t>(std::count(exported.begin(), exported.end(), '\n')), rows.size() + 1);
  // Bad input: not a results folder, an unknown table.
  EXPECT_EQ(Exit("export " + dir_.string()), 2);
  EXPECT_NE(LastErr().find("no record here"), std::string::npos) << LastErr();
  EXPECT_EQ(Exit("export " + results.string() + " --table nonsense"), 2);
  EXPECT_EQ(Exit("run --resume " + (dir_ / "missing").string()), 2);
  EXPECT_NE(LastErr().find("no such results folder"), std::string::npos) << LastErr();
}

// A failure is recorded with its message in both tables; the progress bar draws on a terminal.
TEST_F(Record, FailuresAreRecordedAndProgressIsShown) {
  const fs::path paper = dir_ / "paper";
  ASSERT_EQ(Exit(std::string("run ") + REHABOPT_SOURCE_DIR + "/studies/exo_gh_paper.toml --progress off --results-dir " +
                paper.string()),
            0)
      << LastErr();
  for (const char* table : {"history", "evaluations"}) {
    int failed = 0;
    for (const json& row : RecordJson(ReadRecord(paper, table))) {
      if (row["status"] == "ok") continue;
      ++failed;
      EXPECT_EQ(row["alpha_deg"], 90.0);  // axis 1 on axis 2: no singular angle to find
      EXPECT_EQ(row["beta_deg"], 0.0);
      EXPECT_FALSE(row["message"].get<std::string>().empty());
      EXPECT_TRUE(row["manipulability.mu_max"].is_null());
    }
    EXPECT_EQ(failed, 1) << table;
  }
  ASSERT_EQ(Exit("run " + study_ + " --threads 1 --progress bar --results-dir " + (dir_ / "bar").string()), 0) << LastErr();
  const std::string err = LastErr();
  EXPECT_NE(err.find("\rgrid  ["), std::string::npos) << err;
  EXPECT_NE(err.find("/41 evaluations ("), std::string::npos) << err;
  EXPECT_NE(err.find("/s, "), std::string::npos) << err;
}

// The cache serves an evaluation only under the same evaluator settings.
TEST_F(Record, CacheKeyChangesWithEverySettingThatChangesValues) {
  const rehabopt::Study base = ParseStudy(SlowStudy(1000), "a.toml");
  const std::string key = EvaluationSettingsKey(base);
  EXPECT_EQ(EvaluationSettingsKey(ParseStudy(SlowStudy(1000), "b.toml")), key);
  EXPECT_NE(EvaluationSettingsKey(ParseStudy(SlowStudy(1001), "a.toml")), key);  // a setting
  std::string other_parameter = SlowStudy(1000);
  other_parameter.replace(other_parameter.find("e_mm = 100.0"), 12, "e_mm = 101.0");
  EXPECT_NE(EvaluationSettingsKey(ParseStudy(other_parameter, "a.toml")), key);  // a fixed parameter
  std::string other_budget = SlowStudy(1000);
  other_budget.replace(other_budget.find("max_evaluations = 40"), 20, "max_evaluations = 50");
  EXPECT_EQ(EvaluationSettingsKey(ParseStudy(other_budget, "a.toml")), key);  // solver options do not count

  // Stored and served back bit for bit; a record under other settings serves nothing.
  const fs::path results = dir_ / "cache";
  fs::create_directories(results);
  const std::vector<double> x{0.8};
  PointValue computed;
  {
    EvaluationRecord record(results, base, "resolved", false);
    const StudyProblem problem(base, &record);
    problem.Evaluate(x, computed);
    ASSERT_TRUE(computed.status.ok());
    EXPECT_EQ(record.computed(), 1);
  }
  {
    EvaluationRecord record(results, base, "resolved", true);
    PointValue served;
    ASSERT_TRUE(record.Find(x, served));
    EXPECT_EQ(served.objective, computed.objective);
    EXPECT_EQ(served.outputs, computed.outputs);
    const std::vector<double> other{0.9};
    EXPECT_FALSE(record.Find(other, served));
  }
  const rehabopt::Study changed = ParseStudy(SlowStudy(1001), "a.toml");
  EvaluationRecord record(results, changed, "resolved", true);
  PointValue served;
  EXPECT_FALSE(record.Find(x, served));
  EXPECT_EQ(record.cached(), 0);
}

}  // namespace
}  // namespace rehabopt
