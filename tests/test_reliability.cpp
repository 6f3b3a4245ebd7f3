// Hostile conditions around a run: a disk that fills, two processes on one folder, a
// damaged or edited results folder, a resume that contradicts its run, and the row-for-row
// record a killed and resumed run must leave.
#include <gtest/gtest.h>

#include <signal.h>
#include <sqlite3.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <thread>

#include "cli_fixture.hpp"
#include "engine/record.hpp"

namespace rehabopt {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;

// The GH joint: SLSQP first (analytic gradients: every evaluation is a gradient row), then
// the 1-degree grid, which has one failing node, (alpha, beta) = (90, 0) deg, skipped; beta
// is the first variable so that the failure comes early in the grid.
constexpr const char* kGradientsAndFailures = R"([study]
name = "reliability"
[problem]
kind = "exoskeleton.gh_joint"
[[design]]
name = "beta_deg"
lower = 0.0
upper = 90.0
initial = 45.0
grid_step = 1.0
[[design]]
name = "alpha_deg"
lower = 0.0
upper = 90.0
initial = 30.0
grid_step = 1.0
[objective]
evaluator = "singular_flexion_angle"
output = "margin_deg"
sense = "maximize"
[[constraint]]
evaluator = "manipulability"
output = "mu_max"
lower = 0.85
upper = 0.95
[[solver]]
backend = "nlopt:LD_SLSQP"
max_evaluations = 200
[[solver]]
backend = "grid"
max_evaluations = 10000
on_evaluation_failure = "skip"
)";

int CountRows(const fs::path& results, const char* table) {
  sqlite3* db = nullptr;
  int n = -1;
  const fs::path file = results / EvaluationRecord::kFileName;
  if (sqlite3_open_v2(file.c_str(), &db, SQLITE_OPEN_READONLY, nullptr) == SQLITE_OK) {
    sqlite3_stmt* st = nullptr;
    const std::string sql = std::string("SELECT count(*) FROM ") + table;
    if (sqlite3_prepare_v2(db, sql.c_str(), -1, &st, nullptr) == SQLITE_OK && sqlite3_step(st) == SQLITE_ROW) {
      n = sqlite3_column_int(st, 0);
    }
    sqlite3_finalize(st);
  }
  sqlite3_close(db);
  return n;
}

// The evaluations table without what differs between runs of one study: wall times, ids.
json Evaluations(const fs::path& results) {
  json rows = RecordJson(ReadRecord(results, "evaluations"));
  for (json& r : rows) {
    r.erase("wall_time_s");
    r.erase("id");
  }
  return rows;
}

class Reliability : public rehabopt_test::CliTest {
 protected:
  void SetUp() override {
    CliTest::SetUp();
    study_ = Write("study.toml", kGradientsAndFailures);
  }

  // Waits (at most 60 s) until the record under `results` has `rows` evaluations.
  static void WaitForRows(const fs::path& results, int rows) {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
    while (CountRows(results, "evaluations") < rows && std::chrono::steady_clock::now() < deadline) {
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
  }

  std::string study_;
};

TEST_F(Reliability, KilledAndResumedRunLeavesTheUninterruptedEvaluationsRowForRow) {
  const fs::path whole = dir_ / "whole", killed = dir_ / "killed";
  ASSERT_EQ(Exit("run " + study_ + " --threads 1 --progress off --results-dir " + whole.string()), 0) << LastErr();
  const json expected = Evaluations(whole);
  int gradient_rows = 0, failed_rows = 0, failed_at = -1;
  for (std::size_t i = 0; i < expected.size(); ++i) {
    gradient_rows += expected[i]["gradient"].get<int>();
    if (expected[i]["status"] == "failed" && failed_at < 0) failed_at = static_cast<int>(i);
    failed_rows += expected[i]["status"] == "failed" ? 1 : 0;
  }
  ASSERT_GT(gradient_rows, 5);
  ASSERT_EQ(failed_rows, 1);

  // Killed after the gradient rows and the failure: both must be served again, not recomputed.
  const pid_t pid = Spawn({"run", study_, "--threads", "1", "--progress", "off", "--results-dir", killed.string()});
  WaitForRows(killed, failed_at + 50);
  kill(pid, SIGKILL);
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status)) << "the run ended before it was killed; " << CountRows(killed, "evaluations");
  const int kept = CountRows(killed, "evaluations");
  ASSERT_GT(kept, failed_at);
  ASSERT_LT(kept, static_cast<int>(expected.size()));

  ASSERT_EQ(Exit("run --resume " + killed.string() + " --progress off --format json"), 0) << LastErr();
  EXPECT_EQ(Evaluations(killed), expected);
  const json summary = json::parse(LastOut());
  EXPECT_GE(summary["record"]["served_from_record"].get<int>(), kept);
  EXPECT_EQ(summary["record"]["computed"].get<int>(), static_cast<int>(expected.size()) - kept);
  // A second resume of the finished run computes nothing and changes nothing.
  ASSERT_EQ(Exit("run --resume " + killed.string() + " --progress off --format json"), 0) << LastErr();
  EXPECT_EQ(json::parse(LastOut())["record"]["computed"], 0);
  EXPECT_EQ(Evaluations(killed), expected);
}

TEST_F(Reliability, AFullDiskEndsTheRunWithExitOneAndTheRecordResumes) {
  const fs::path whole = dir_ / "whole", full = dir_ / "full";
  ASSERT_EQ(Exit("run " + study_ + " --threads 1 --progress off --results-dir " + whole.string()), 0) << LastErr();
  // A file-size limit of 256 KiB stands for a disk that fills mid-run (the record of the
  // whole run is about 2 MB).
  const std::string cmd = "ulimit -f 256; exec " + std::string(REHABOPT_CLI) + " run " + study_ +
                          " --threads 1 --progress off --results-dir " + full.string() + " >" + (dir_ / "out").string() +
                          " 2>" + (dir_ / "err").string();
  const int status = std::system(("bash -c '" + cmd + "'").c_str());
  ASSERT_TRUE(WIFEXITED(status)) << "the run must not crash";
  EXPECT_EQ(WEXITSTATUS(status), 1) << LastErr();
  const std::string err = LastErr();
  EXPECT_NE(err.find((full / "record.sqlite").string()), std::string::npos) << err;
  EXPECT_NE(err.find("File too large"), std::string::npos) << err;  // the operating system's reason
  EXPECT_NE(err.find("rehabopt run --resume " + full.string()), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(full / "summary.json"));
  for (const auto& entry : fs::directory_iterator(full)) {
    EXPECT_NE(entry.path().extension(), ".tmp") << "a half-written file was left: " << entry.path();
  }
  // Space again: the resume completes the record to the uninterrupted one.
  ASSERT_EQ(Exit("run --resume " + full.string() + " --progress off"), 0) << LastErr();
  EXPECT_EQ(Evaluations(full), Evaluations(whole));
}

TEST_F(Reliability, AnUnwritableResultsFolderExitsOneAndLeavesNothing) {
  // A results folder that cannot be made (its parent is a file; root ignores permissions).
  Write("file", "not a folder");
  EXPECT_EQ(Exit("run " + study_ + " --progress off --output-dir " + (dir_ / "file" / "results").string()), 1);
  EXPECT_NE(LastErr().find("Not a directory"), std::string::npos) << LastErr();
  EXPECT_EQ(Exit("run " + study_ + " --progress off --results-dir " + (dir_ / "file" / "run").string()), 1);
  EXPECT_NE(LastErr().find((dir_ / "file" / "run").string() + ": cannot create the results folder: Not a directory"),
            std::string::npos)
      << LastErr();
  EXPECT_EQ(rehabopt_test::Slurp(dir_ / "file"), "not a folder");
}

TEST_F(Reliability, AResultsFolderIsOwnedByOneProcessAtATime) {
  // A slow study: the same with 400,000-sample Monte-Carlo evaluations of a cable robot.
  const std::string slow = Write("slow.toml", R"([study]
name = "slow"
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
grid_step = 10.0
[objective]
evaluator = "workspace_area"
output = "closure_area_m2"
sense = "maximize"
samples = 400000
[solver]
backend = "grid"
)");
  const fs::path results = dir_ / "r";
  const pid_t pid = Spawn({"run", slow, "--threads", "1", "--progress", "off", "--results-dir", results.string()});
  WaitForRows(results, 2);
  // A resume (or a second run into the folder) while the first still runs is refused.
  const rehabopt_test::Result second = Run("run --resume " + results.string() + " --progress off");
  EXPECT_EQ(second.exit_code, 2);
  EXPECT_NE(second.err.find("in use by another rehabopt process (PID " + std::to_string(pid) + ")"), std::string::npos)
      << second.err;
  EXPECT_EQ(Exit("run " + slow + " --progress off --results-dir " + results.string()), 2);
  kill(pid, SIGKILL);
  waitpid(pid, nullptr, 0);
  // The kernel released the lock with the process: the folder resumes, and keeps its seed.
  EXPECT_EQ(Exit("run --resume " + results.string() + " --seed 5 --progress off"), 2);
  EXPECT_NE(LastErr().find("contradicts the seed of the run being resumed (1"), std::string::npos) << LastErr();
  EXPECT_EQ(Exit("run --resume " + results.string() + " --progress off"), 0) << LastErr();
}

TEST_F(Reliability, ADamagedRecordOrAnEditedResolvedStudyIsRefusedOnResume) {
  const fs::path results = dir_ / "r";
  ASSERT_EQ(Exit("run " + study_ + " --progress off --results-dir " + results.string()), 0) << LastErr();
  const fs::path record = results / EvaluationRecord::kFileName, resolved = results / "study.resolved.toml";
  const std::string original = rehabopt_test::Slurp(resolved);

  std::string edited = original;
  edited.replace(edited.find("max_evaluations = 200"), 21, "max_evaluations = 201");
  std::ofstream(resolved, std::ios::trunc) << edited;
  EXPECT_EQ(Exit("run --resume " + results.string() + " --progress off"), 2);
  EXPECT_NE(LastErr().find("study.resolved.toml was changed after the run started (line "), std::string::npos)
      << LastErr();
  EXPECT_NE(LastErr().find("is now \"max_evaluations = 201\", the run wrote \"max_evaluations = 200\""),
            std::string::npos)
      << LastErr();
  EXPECT_EQ(rehabopt_test::Slurp(resolved), edited) << "a refused resume must not rewrite the folder";
  std::ofstream(resolved, std::ios::trunc) << original;

  fs::remove(results / "record.sqlite-wal");
  fs::remove(results / "record.sqlite-shm");
  fs::copy_file(record, dir_ / "saved.sqlite");
  std::ofstream(record, std::ios::trunc).flush();
  EXPECT_EQ(Exit("run --resume " + results.string() + " --progress off"), 2);
  EXPECT_NE(LastErr().find("the record is empty (0 bytes)"), std::string::npos) << LastErr();
  std::ofstream(record, std::ios::trunc) << std::string(5000, 'x');
  EXPECT_EQ(Exit("run --resume " + results.string() + " --progress off"), 2);
  EXPECT_NE(LastErr().find("not a record of a rehabopt run"), std::string::npos) << LastErr();
  fs::copy_file(dir_ / "saved.sqlite", record, fs::copy_options::overwrite_existing);
  EXPECT_EQ(Exit("run --resume " + results.string() + " --progress off"), 0) << LastErr();
}

TEST_F(Reliability, BatchesStartedTogetherGetTheirOwnFolders) {
  const std::string small = Write("small.toml", std::string(kGradientsAndFailures).replace(
                                                    std::string(kGradientsAndFailures).find("grid_step = 1.0"), 15,
                                                    "grid_step = 10.0"));
  const pid_t a = Spawn({"batch", small, "--output-dir", results().string()});
  const pid_t b = Spawn({"batch", small, "--output-dir", results().string()});
  int sa = 0, sb = 0;
  waitpid(a, &sa, 0);
  waitpid(b, &sb, 0);
  ASSERT_TRUE(WIFEXITED(sa) && WIFEXITED(sb));
  EXPECT_EQ(WEXITSTATUS(sa), 0);
  EXPECT_EQ(WEXITSTATUS(sb), 0);
  std::set<std::string> batches, runs;
  for (const auto& e : fs::directory_iterator(results() / "batch")) batches.insert(e.path().string());
  for (const auto& e : fs::directory_iterator(results() / "reliability")) runs.insert(e.path().string());
  EXPECT_EQ(batches.size(), 2u);
  EXPECT_EQ(runs.size(), 2u);
  for (const std::string& run : runs) EXPECT_TRUE(fs::exists(fs::path(run) / "summary.json")) << run;
}

}  // namespace
}  // namespace rehabopt
