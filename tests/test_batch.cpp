// `rehabopt batch`: parallel studies give the optima of the same studies run one by one;
// bad files stop a batch before anything runs; an interrupted batch resumes.
#include <gtest/gtest.h>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "cli_fixture.hpp"
#include "engine/files.hpp"
#include "engine/run.hpp"
#include "study_text.hpp"

namespace {
namespace fs = std::filesystem;
using nlohmann::json;

using Batch = rehabopt_test::CliTest;

TEST_F(Batch, TwoJobsGiveTheOptimaOfRunningOneByOne) {
  const std::string sweep = Study("cable_attachment_sweep.toml"), target = Study("exo_gh_target.toml");
  ASSERT_EQ(Exit("batch " + sweep + " " + target + " --jobs 2 --threads 1 --output-dir " + (dir_ / "batch").string()),
            0)
      << LastErr();
  const fs::path folder = BatchFolder();
  const json manifest = rehabopt::ReadJsonFile(folder / "batch.json");
  ASSERT_EQ(manifest["entries"].size(), 4u);  // three frame heights and the GH study
  EXPECT_EQ(manifest["jobs"], 2);
  EXPECT_EQ(manifest["threads_per_study"], 1);
  const std::string table = LastOut();
  for (const json& e : manifest["entries"]) {
    EXPECT_EQ(e["exit_code"], 0) << e.dump();
    EXPECT_NE(table.find(e["name"].get<std::string>()), std::string::npos) << table;
    const json batched = rehabopt::ReadJsonFile(rehabopt_test::EntryDir(folder, e) / "summary.json");
    const int point = e["sweep_point"];
    const std::string file = e["file"];
    ASSERT_EQ(Exit("run " + file + (point >= 0 ? " --sweep-point " + std::to_string(point) : "") +
                  " --threads 1 --progress off --format json --output-dir " + (dir_ / "single").string()),
              0)
        << LastErr();
    const json single = json::parse(LastOut());
    EXPECT_EQ(single["study"]["name"], e["name"]);
    EXPECT_EQ(rehabopt_test::Optima(single), rehabopt_test::Optima(batched)) << e["name"];
  }
  // The batch's report (the studies side by side), also made from the batch folder on demand.
  EXPECT_TRUE(fs::exists(folder / "report.html"));
  ASSERT_EQ(Exit("report " + folder.string() + " --output " + (dir_ / "again.html").string()), 0) << LastErr();
  EXPECT_NE(rehabopt_test::Slurp(dir_ / "again.html").find("cable_attachment_sweep.b_mm-800"), std::string::npos);
  // The comparison names the swept values and the optimum of each.
  EXPECT_NE(table.find("cable_attachment_sweep.b_mm-600"), std::string::npos) << table;
  EXPECT_NE(table.find("33.3196"), std::string::npos) << table;  // the GH target's optimum, alpha
  // The table fits a 120-column terminal (it has 5 design variables' columns and more).
  std::istringstream lines(table);
  for (std::string line; std::getline(lines, line);) EXPECT_LE(line.size(), 120u) << line;
  // --format json prints the manifest; resuming a finished batch recomputes nothing.
  ASSERT_EQ(Exit("batch --resume " + folder.string() + " --format json"), 0) << LastErr();
  EXPECT_EQ(json::parse(LastOut()), rehabopt::ReadJsonFile(folder / "batch.json"));
}

// A [sweep] over an evaluator setting (the load moment the frame must balance) runs in
// batch: each study has its value in its constraint's settings, and the smallest frame
// grows with the moment (0.36 m² at the bounds for 2 and 20 N m, more for 40).
TEST_F(Batch, ASweepOverAnEvaluatorSettingRuns) {
  const std::string study = Write("moment.toml", R"([study]
name = "moment_sweep"
[problem]
kind = "cable_robot.planar_rectangle"
t_min_N = 10.0
t_max_N = 500.0
e_mm = 100.0
f_mm = 250.0
[sweep]
load_moment_N_m = [2.0, 20.0, 40.0]
[[design]]
name = "a_mm"
lower = 300.0
upper = 1500.0
[[design]]
name = "b_mm"
lower = 300.0
upper = 1500.0
[objective]
evaluator = "cable_geometry"
output = "footprint_m2"
sense = "minimize"
[[constraint]]
evaluator = "tension_feasibility"
output = "margin_N"
lower = 90.0
[[solver]]
backend = "nlopt:LN_COBYLA"
max_evaluations = 300
)");
  ASSERT_EQ(Exit("batch " + study + " --jobs 2 --threads 1 --format json --output-dir " + (dir_ / "batch").string()), 0)
      << LastErr();
  const json manifest = json::parse(LastOut());
  ASSERT_EQ(manifest["entries"].size(), 3u);
  std::vector<double> footprints;
  for (const json& e : manifest["entries"]) {
    const fs::path results = rehabopt_test::EntryDir(BatchFolder(), e);
    const json s = rehabopt::ReadJsonFile(results / "summary.json");
    const double moment = s["study"]["sweep"]["load_moment_N_m"];
    const std::string resolved = rehabopt_test::Slurp(results / "study.resolved.toml");
    char line[64];
    std::snprintf(line, sizeof line, "load_moment_N_m = %.1f\n", moment);
    EXPECT_NE(resolved.find(line), std::string::npos) << resolved;
    footprints.push_back(e["result"]["best"]["objective"]);
  }
  EXPECT_NEAR(footprints[0], 0.36, 1e-6);
  EXPECT_NEAR(footprints[1], 0.36, 1e-6);
  EXPECT_GT(footprints[2], footprints[1] + 0.01);
}

// A [sweep] over a setting of several numbers (the load box) and over a solver setting
// (the grid's points per axis) runs in batch: every study has its values where they go.
TEST_F(Batch, ASweepOverALoadBoxAndASolverSettingRuns) {
  const std::string study = Write("box.toml", R"([study]
name = "box_sweep"
[problem]
kind = "cable_robot.planar_rectangle"
t_min_N = 10.0
t_max_N = 500.0
e_mm = 100.0
f_mm = 250.0
[sweep]
load_N = [[50.0, 50.0], [150.0, 100.0]]
solver.grid_points = [2, 3]
[[design]]
name = "a_mm"
lower = 600.0
upper = 1200.0
[[design]]
name = "b_mm"
lower = 600.0
upper = 1200.0
[objective]
evaluator = "cable_geometry"
output = "footprint_m2"
sense = "minimize"
[[constraint]]
evaluator = "tension_feasibility"
output = "margin_N"
lower = 50.0
region_nodes = 2
[solver]
backend = "grid"
)");
  ASSERT_EQ(Exit("batch " + study + " --jobs 2 --threads 1 --output-dir " + (dir_ / "batch").string()), 0) << LastErr();
  const std::string table = LastOut();
  EXPECT_NE(table.find("swept load_N"), std::string::npos) << table;
  EXPECT_NE(table.find("[150, 100]"), std::string::npos) << table;
  const json manifest = rehabopt::ReadJsonFile(BatchFolder() / "batch.json");
  ASSERT_EQ(manifest["entries"].size(), 4u);
  EXPECT_EQ(manifest["entries"][1]["name"], "box_sweep.load_N-50_50.solver.grid_points-3");
  for (const json& e : manifest["entries"]) {
    ASSERT_EQ(e["exit_code"], 0) << e.dump();
    const fs::path results = rehabopt_test::EntryDir(BatchFolder(), e);
    const json s = rehabopt::ReadJsonFile(results / "summary.json");
    const json& sweep = s["study"]["sweep"];
    const int points = sweep["solver.grid_points"];
    EXPECT_EQ(s["runs"][0]["evaluations"], points * points);  // two design variables
    const std::string resolved = rehabopt_test::Slurp(results / "study.resolved.toml");
    EXPECT_NE(resolved.find("grid_points = " + std::to_string(points) + "\n"), std::string::npos) << resolved;
    const std::vector<double> box = sweep["load_N"];
    char line[64];
    std::snprintf(line, sizeof line, "load_N = [%.1f, %.1f]", box[0], box[1]);
    EXPECT_NE(resolved.find(line), std::string::npos) << resolved;
  }
}

// A text table wider than the terminal is printed in parts of at most 120 columns, each
// repeating the first column; every cell appears once per part it belongs to.
TEST(TextTable, AWideTableIsPrintedInPartsThatFit) {
  std::vector<std::vector<std::string>> rows{{"name"}, {"first-row"}, {"second"}};
  for (int c = 0; c < 12; ++c) {
    rows[0].push_back("column_" + std::to_string(c) + "_mm");
    rows[1].push_back(std::to_string(1000 + c) + ".25");
    rows[2].push_back("\u03bc=" + std::to_string(c));  // a two-byte character counts as one column
  }
  const std::string text = rehabopt::RenderTable(rows, false);
  std::istringstream lines(text);
  int headers = 0;
  for (std::string line; std::getline(lines, line);) {
    std::size_t columns = 0;
    for (const unsigned char ch : line) columns += (ch & 0xC0) != 0x80 ? 1 : 0;
    EXPECT_LE(columns, rehabopt::kTextTableWidth) << line;
    headers += line.rfind("name", 0) == 0 ? 1 : 0;
  }
  EXPECT_GE(headers, 2) << text;  // it did not fit in one part
  for (const auto& row : rows) {
    for (std::size_t c = 1; c < row.size(); ++c) EXPECT_NE(text.find(row[c]), std::string::npos) << row[c];
  }
  // Markdown is never split.
  const std::string markdown = rehabopt::RenderTable(rows, true);
  EXPECT_EQ(std::count(markdown.begin(), markdown.end(), '\n'), 4);
}

TEST_F(Batch, ABadStudyFileStopsTheBatchBeforeAnythingRuns) {
  std::ofstream(dir_ / "bad.toml") << "[study]\nname = \"bad\"\n[problem]\nkind = \"nonsense\"\n";
  EXPECT_EQ(Exit("batch " + Study("exo_gh_target.toml") + " " + (dir_ / "bad.toml").string() + " --output-dir " +
                (dir_ / "results").string()),
            2);
  EXPECT_NE(LastErr().find("bad.toml:4:8: unknown problem kind 'nonsense'"), std::string::npos) << LastErr();
  EXPECT_FALSE(fs::exists(dir_ / "results"));
  // Two entries with one name would share a results folder.
  EXPECT_EQ(Exit("batch " + Study("exo_gh_target.toml") + " " + Study("exo_gh_target.toml") + " --output-dir " +
                (dir_ / "results").string()),
            2);
  EXPECT_NE(LastErr().find("already in this batch"), std::string::npos) << LastErr();
  EXPECT_EQ(Exit("batch --jobs 2"), 2);  // neither studies nor --resume
}

// A sweep of three slow studies (each ~0.5 s), stopped with Ctrl-C during the second.
TEST_F(Batch, InterruptedBatchResumesWhereItStopped) {
  const fs::path study = dir_ / "slow.toml";
  std::ofstream(study) << rehabopt::study_text::CableAreaGrid(
      "slow", "[sweep]\ne_mm = [90.0, 100.0, 110.0]", 50.0, 200000,
      "[[solver]]\nbackend = \"grid\"\n[[solver]]\nbackend = \"nlopt:LN_COBYLA\"\nmax_evaluations = 40\n");
  const fs::path results = dir_ / "results";
  const pid_t pid = Spawn({"batch", study.string(), "--jobs", "1", "--threads", "1", "--output-dir", results.string()});
  // Wait until the second study has a record, then press Ctrl-C.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  auto second_started = [&] {
    if (!fs::exists(results / "batch")) return false;
    for (const auto& d : fs::directory_iterator(results / "batch")) {
      if (fs::exists(d.path() / "runs" / "slow.e_mm-100" / "record.sqlite")) return true;
    }
    return false;
  };
  while (!second_started() && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  kill(pid, SIGINT);
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 130) << LastErr();
  const fs::path folder = BatchFolder();
  EXPECT_NE(LastErr().find("rehabopt batch --resume " + folder.string()), std::string::npos) << LastErr();
  json manifest = rehabopt::ReadJsonFile(folder / "batch.json");
  ASSERT_EQ(manifest["entries"].size(), 3u);
  EXPECT_EQ(manifest["entries"][0]["exit_code"], 0);
  EXPECT_EQ(manifest["entries"][1]["exit_code"], 130);  // stopped cleanly, its record kept
  EXPECT_FALSE(manifest["entries"][2].contains("exit_code"));  // never started
  const auto first_summary = fs::last_write_time(rehabopt_test::EntryDir(folder, manifest["entries"][0]) /
                                                 "summary.json");

  ASSERT_EQ(Exit("batch --resume " + folder.string()), 0) << LastErr();
  manifest = rehabopt::ReadJsonFile(folder / "batch.json");
  for (const json& e : manifest["entries"]) EXPECT_EQ(e["exit_code"], 0) << e.dump();
  // The finished study was not run again; the stopped one continued from its record.
  EXPECT_EQ(fs::last_write_time(rehabopt_test::EntryDir(folder, manifest["entries"][0]) / "summary.json"),
            first_summary);
  const json resumed = rehabopt::ReadJsonFile(rehabopt_test::EntryDir(folder, manifest["entries"][1]) / "summary.json");
  EXPECT_GT(resumed["record"]["served_from_record"].get<int>(), 0);
  EXPECT_EQ(resumed["runs"][0]["evaluations"], 21);
}

}  // namespace
