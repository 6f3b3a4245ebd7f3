// Every stop within a second: SIGTERM (a scheduler's time limit) and SIGHUP stop a run as
// Ctrl-C does, with their own exit codes; a long Monte-Carlo evaluation and a many-cable
// workspace analysis stop between their chunks, the evaluation cut short left unrecorded.
#include <gtest/gtest.h>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <thread>

#include "cli_fixture.hpp"
#include "engine/files.hpp"
#include "study_text.hpp"

namespace rehabopt {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;

class Stops : public rehabopt_test::CliTest {
 protected:
  // Sends `signal` to a run once `ready()` holds, and waits for its end: the exit status and
  // the seconds from the signal to the end.
  template <typename Ready>
  std::pair<int, double> StopWhen(pid_t pid, int signal, Ready ready) {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
    while (!ready() && std::chrono::steady_clock::now() < deadline) {
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    kill(pid, signal);
    const auto sent = std::chrono::steady_clock::now();
    int status = 0;
    waitpid(pid, &status, 0);
    return {status, std::chrono::duration<double>(std::chrono::steady_clock::now() - sent).count()};
  }
  // `rehabopt run STUDY` into `results` on `threads` threads, stopped with Ctrl-C 1.5 s after
  // it started (once its folder has `file`): the exit code, and the seconds the stop took.
  std::pair<int, double> StopMidway(const std::string& study, const fs::path& results, const char* file,
                                    const char* threads) {
    const pid_t pid = Spawn({"run", study, "--threads", threads, "--progress", "off", "--results-dir", results.string()});
    const auto started = std::chrono::steady_clock::now();
    const auto [status, seconds] = StopWhen(pid, SIGINT, [&] {
      return fs::exists(results / file) && std::chrono::steady_clock::now() - started > std::chrono::milliseconds(1500);
    });
    EXPECT_TRUE(WIFEXITED(status));
    return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, seconds};
  }
};

// The GH joint's 91 x 91 grid: 8,281 quick evaluations, each a row of the record.
const std::string kGrid = study_text::Replace(study_text::kGhGrid, "backend = \"grid\"\n",
                                              "backend = \"grid\"\ngrid_points = 91\nmax_evaluations = 10000\n");

TEST_F(Stops, SigtermAndSighupStopARunAsCtrlCDoesWithTheirOwnExitCodes) {
  const std::string study = Write("grid.toml", kGrid);
  const fs::path whole = dir_ / "whole";
  ASSERT_EQ(Exit("run " + study + " --threads 1 --progress off --results-dir " + whole.string()), 0) << LastErr();
  for (const auto& [signal, code] : {std::pair{SIGTERM, 143}, std::pair{SIGHUP, 129}}) {
    const fs::path results = dir_ / ("stopped-" + std::to_string(signal));
    const pid_t pid = Spawn({"run", study, "--threads", "1", "--progress", "off", "--results-dir", results.string()});
    const auto [status, seconds] =
        StopWhen(pid, signal, [&] { return rehabopt_test::CountRows(results, "evaluations") >= 100; });
    ASSERT_TRUE(WIFEXITED(status)) << "signal " << signal;
    EXPECT_EQ(WEXITSTATUS(status), code) << rehabopt_test::Slurp(dir_ / "err");
    EXPECT_LT(seconds, 5.0);  // "within a second" on an idle machine; generous for a shared one
    const json summary = ReadJsonFile(results / "summary.json");
    EXPECT_EQ(summary["interrupted"], true);
    EXPECT_EQ(summary["exit_code"], code);
    ASSERT_EQ(Exit("run --resume " + results.string() + " --progress off"), 0) << LastErr();
    EXPECT_EQ(rehabopt_test::ComparableRecord(results, "evaluations"), rehabopt_test::ComparableRecord(whole, "evaluations"));
  }
}

// Each evaluation takes 10^8 samples (seconds): a stop comes between sample chunks, and the
// evaluation it cut short is not recorded.
TEST_F(Stops, AMonteCarloEvaluationStopsBetweenItsChunks) {
  const std::string study = Write("big.toml", study_text::CableAreaGrid("big", "e_mm = 100.0", 500.0, 100000000));
  const fs::path results = dir_ / "big";
  const auto [code, seconds] = StopMidway(study, results, "record.sqlite", "1");
  EXPECT_EQ(code, 130) << rehabopt_test::Slurp(dir_ / "err");
  EXPECT_LT(seconds, 5.0);
  // Finished evaluations only: each has its 10^8 samples (none was cut short and kept).
  for (const json& row : rehabopt_test::ComparableRecord(results, "evaluations")) {
    EXPECT_EQ(row["status"], "ok");
    EXPECT_EQ(row["mc_samples"], 100000000);
  }
  EXPECT_EQ(ReadJsonFile(results / "summary.json")["runs"][0]["termination"], "interrupted");
}

// A workspace analysis of a 64-cable robot (each sample an LP of 64 tensions per
// orientation): Ctrl-C ends it within the sample in progress.
TEST_F(Stops, AManyCableWorkspaceAnalysisStopsOnCtrlC) {
  std::string problem = "[problem]\nkind = \"cable_robot.planar\"\ncables = 64\nt_min_N = 10.0\nt_max_N = 500.0\n";
  for (int i = 1; i <= 64; ++i) {
    const double a = 2 * M_PI * (i - 0.5) / 64;
    const std::string n = std::to_string(i);
    problem += "anchor_" + n + "_x_mm = " + std::to_string(1000 * std::cos(a)) + "\nanchor_" + n +
               "_y_mm = " + std::to_string(1000 * std::sin(a)) + "\nattachment_" + n + "_x_mm = " +
               std::to_string(100 * std::cos(a)) + "\nattachment_" + n + "_y_mm = " + std::to_string(100 * std::sin(a)) +
               "\n";
  }
  const std::string study = Write("many.toml", "[study]\nname = \"many\"\n" + problem +
                                                   "[[analysis]]\nkind = \"cable_robot.workspace\"\nsamples = 200000\n");
  const fs::path results = dir_ / "many";
  const auto [code, seconds] = StopMidway(study, results, "study.resolved.toml", "2");
  EXPECT_EQ(code, 130) << rehabopt_test::Slurp(dir_ / "err");
  EXPECT_LT(seconds, 5.0);
  const json summary = ReadJsonFile(results / "summary.json");
  EXPECT_EQ(summary["interrupted"], true);
  EXPECT_FALSE(summary.contains("analyses")) << summary["analyses"].dump().substr(0, 2000);  // cut short: left for a rerun
}

}  // namespace
}  // namespace rehabopt
