// Hostile conditions around a run: a disk that fills, two processes on one folder, a
// damaged or edited results folder, a resume that contradicts its run, and the row-for-row
// record a killed and resumed run must leave.
#include <gtest/gtest.h>

#include <signal.h>
#include <sqlite3.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <thread>

#include "cli_fixture.hpp"
#include "study_text.hpp"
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

// A slow study: a cable robot's 400,000-sample workspace per evaluation (about 20 ms).
const std::string kSlow = rehabopt::study_text::CableAreaGrid("slow", "e_mm = 100.0", 10.0, 400000);

class Reliability : public rehabopt_test::CliTest {
 protected:
  void SetUp() override {
    CliTest::SetUp();
    study_ = Write("study.toml", kGradientsAndFailures);
  }

  // Waits (at most 60 s) until the record under `results` has `rows` evaluations.

  std::string study_;
};

TEST_F(Reliability, KilledAndResumedRunLeavesTheUninterruptedEvaluationsRowForRow) {
  const fs::path whole = dir_ / "whole", killed = dir_ / "killed";
  ASSERT_EQ(Exit("run " + study_ + " --threads 1 --progress off --results-dir " + whole.string()), 0) << LastErr();
  const json expected = rehabopt_test::ComparableRecord(whole, "evaluations");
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
  rehabopt_test::WaitForRows(killed, failed_at + 50);
  kill(pid, SIGKILL);
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status)) << "the run ended before it was killed; " << rehabopt_test::CountRows(killed, "evaluations");
  const int kept = rehabopt_test::CountRows(killed, "evaluations");
  ASSERT_GT(kept, failed_at);
  ASSERT_LT(kept, static_cast<int>(expected.size()));

  ASSERT_EQ(Exit("run --resume " + killed.string() + " --progress off --format json"), 0) << LastErr();
  EXPECT_EQ(rehabopt_test::ComparableRecord(killed, "evaluations"), expected);
  const json summary = json::parse(LastOut());
  EXPECT_EQ(summary["study"]["threads"], 1);  // the run's --threads, kept by the resume
  EXPECT_GE(summary["record"]["served_from_record"].get<int>(), kept);
  EXPECT_EQ(summary["record"]["computed"].get<int>(), static_cast<int>(expected.size()) - kept);
  // A second resume of the finished run computes nothing and changes nothing.
  ASSERT_EQ(Exit("run --resume " + killed.string() + " --progress off --format json"), 0) << LastErr();
  EXPECT_EQ(json::parse(LastOut())["record"]["computed"], 0);
  EXPECT_NE(LastErr().find("the run was already complete"), std::string::npos) << LastErr();
  EXPECT_EQ(rehabopt_test::ComparableRecord(killed, "evaluations"), expected);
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
  EXPECT_EQ(rehabopt_test::ComparableRecord(full, "evaluations"), rehabopt_test::ComparableRecord(whole, "evaluations"));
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
  const std::string slow = Write("slow.toml", kSlow);
  const fs::path results = dir_ / "r";
  const pid_t pid = Spawn({"run", slow, "--threads", "1", "--progress", "off", "--results-dir", results.string()});
  rehabopt_test::WaitForRows(results, 2);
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

// A grid's block runs in parallel: the bar counts its evaluations as they finish, not when
// the block is recorded (issue 16: it jumped from 1 to the whole grid).
TEST_F(Reliability, ProgressCountsAGridsEvaluationsAsTheyFinish) {
  const rehabopt_test::Result r = Run("run " + Write("slow.toml", kSlow) + " --threads 2 --progress bar --results-dir " +
                       (dir_ / "r").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::vector<int> counts;
  for (std::size_t at = r.err.find("] "); at != std::string::npos; at = r.err.find("] ", at + 1)) {
    counts.push_back(std::atoi(r.err.c_str() + at + 2));
  }
  ASSERT_GE(counts.size(), 3u) << r.err;
  EXPECT_TRUE(std::is_sorted(counts.begin(), counts.end())) << r.err;
  EXPECT_EQ(counts.back(), 101);
  EXPECT_TRUE(std::any_of(counts.begin(), counts.end(), [](int k) { return k > 1 && k < 101; })) << r.err;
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

// A batch child killed by a signal is a failure of the batch (exit 1, "killed by signal 9"),
// not an interruption; batch --resume completes it from its record.
TEST_F(Reliability, ABatchChildKilledByASignalIsAFailureAndResumes) {
  const std::string slow =
      Write("slow.toml", rehabopt::study_text::CableAreaGrid("slow", "e_mm = 100.0", 50.0, 400000));
  const pid_t batch = Spawn({"batch", slow, "--jobs", "1", "--threads", "1", "--output-dir", results().string()});
  pid_t child = 0;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (child == 0 && std::chrono::steady_clock::now() < deadline) {
    std::ifstream children("/proc/" + std::to_string(batch) + "/task/" + std::to_string(batch) + "/children");
    children >> child;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  ASSERT_GT(child, 0);
  fs::path batch_dir;
  for (const auto& d : fs::directory_iterator(results() / "batch")) batch_dir = d.path();
  const fs::path run_dir = batch_dir / "runs" / "slow";
  rehabopt_test::WaitForRows(run_dir, 3);
  kill(child, SIGKILL);
  int status = 0;
  waitpid(batch, &status, 0);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 1);
  EXPECT_NE(LastErr().find("killed by signal 9"), std::string::npos) << LastErr();
  EXPECT_EQ(Exit("batch --resume " + batch_dir.string()), 0) << LastErr();
  EXPECT_TRUE(fs::exists(run_dir / "summary.json"));
}

// [pareto] points = 1000 (1,000 sub-problems): one Ctrl-C stops the sweep between them.
TEST_F(Reliability, CtrlCStopsAParetoSweepBetweenSubproblems) {
  std::string pareto = kGradientsAndFailures;
  pareto = pareto.replace(pareto.find("[objective]"), 11, "[[objective]]");
  pareto = pareto.replace(pareto.find("[[constraint]]"), 14,
                          "[[objective]]\nevaluator = \"manipulability\"\noutput = \"min_abs_det\"\nsense = "
                          "\"maximize\"\n[[constraint]]");
  pareto = pareto.substr(0, pareto.find("[[solver]]\nbackend = \"grid\"")) + "[pareto]\npoints = 1000\n";
  pareto = pareto.replace(pareto.find("nlopt:LD_SLSQP"), 14, "nlopt:LN_COBYLA");
  const fs::path results = dir_ / "pareto";
  const pid_t pid = Spawn({"run", Write("pareto.toml", pareto), "--threads", "1", "--progress", "off", "--results-dir",
                           results.string()});
  rehabopt_test::WaitForRows(results, 200);
  kill(pid, SIGINT);
  const auto sent = std::chrono::steady_clock::now();
  int status = 0;
  waitpid(pid, &status, 0);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - sent).count();
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 130) << LastErr();
  EXPECT_LT(seconds, 5.0);  // "within a second" on an idle machine; generous for a shared one
  const json summary = json::parse(rehabopt_test::Slurp(results / "summary.json"));
  EXPECT_EQ(summary["runs"][0]["termination"], "interrupted");
  // No sub-problem started after the Ctrl-C (each would make at least one evaluation).
  std::set<int> subproblems;
  for (const json& row : RecordJson(ReadRecord(results, "history"))) subproblems.insert(row["start"].get<int>());
  EXPECT_LT(subproblems.size(), 100u);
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
  std::set<std::string> batches;
  for (const auto& e : fs::directory_iterator(results() / "batch")) batches.insert(e.path().string());
  EXPECT_EQ(batches.size(), 2u);
  for (const std::string& b : batches) {
    EXPECT_TRUE(fs::exists(fs::path(b) / "runs" / "reliability" / "summary.json")) << b;
  }
}

}  // namespace
}  // namespace rehabopt

namespace rehabopt {
namespace {

// A valid cable study (the shipped cable_optimal's problem, COBYLA) to break in one place.
constexpr const char* kCable = R"([study]
name = "cable"
[problem]
kind = "cable_robot.planar_rectangle"
t_min_N = 10.0
t_max_N = 500.0
e_mm = 100.0
f_mm = 250.0
[[design]]
name = "a_mm"
lower = 400.0
upper = 1500.0
[[design]]
name = "b_mm"
lower = 400.0
upper = 1500.0
[objective]
evaluator = "cable_geometry"
output = "footprint_m2"
sense = "minimize"
[[constraint]]
evaluator = "tension_feasibility"
output = "margin_N"
lower = 90.0
load_N = [150.0, 150.0]
[[solver]]
backend = "nlopt:LN_COBYLA"
max_evaluations = 300
)";

std::string With(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return at == std::string::npos ? text : text.replace(at, from.size(), to);
}

// `rehabopt check` of hostile study files: exit 2 and a message that says what is wrong,
// never a crash, a hang or a run that `check` passed and `run` refuses.
class HostileStudy : public rehabopt_test::CliTest {
 protected:
  // Checks `text`: exit 2 and every one of `parts` in the message.
  void Refused(const std::string& text, std::initializer_list<std::string> parts) {
    const std::string file = Write("hostile.toml", text);
    const rehabopt_test::Result r = Run("check " + file);
    EXPECT_EQ(r.exit_code, 2) << r.out << r.err;
    for (const std::string& p : parts) EXPECT_NE(r.err.find(p), std::string::npos) << "'" << p << "' not in: " << r.err;
  }
};

TEST_F(HostileStudy, TheValidBaseLoads) {
  EXPECT_EQ(Exit("check " + Write("base.toml", kCable)), 0) << LastErr();
  EXPECT_EQ(Exit("check " + Write("base.toml", kGradientsAndFailures)), 0) << LastErr();
}

TEST_F(HostileStudy, InputThatWouldOverflowTheParserIsRefusedBeforeParsing) {
  std::string dotted = "[a";
  for (int i = 0; i < 50000; ++i) dotted += ".a";
  Refused(std::string(kCable) + dotted + "]\n", {"hostile.toml:29:", "more than 16 dotted parts", "refused before parsing"});
  std::string dotted_key = "a";
  for (int i = 0; i < 50000; ++i) dotted_key += ".\"a\"";
  Refused(std::string(kCable) + dotted_key + " = 1\n", {"more than 16 dotted parts"});
  Refused(std::string(kCable) + "x = " + std::string(100000, '[') + "\n", {"nested more than 32 deep"});
  Refused(std::string(kCable) + "x = " + std::string(100000, '{') + "\n", {"nested more than 32 deep"});
  std::string keys = kCable;
  for (int i = 0; i < 20001; ++i) keys += "[t" + std::to_string(i) + "]\n";
  Refused(keys, {"more than 20000 keys and tables"});
  Refused(std::string(kCable) + "# " + std::string(2 << 20, 'x') + "\n", {"a study file has at most 1048576"});
  // Dots, brackets and quotes inside strings and comments are not structure.
  const std::string quoted = With(kCable, "name = \"cable\"",
                                  "name = \"cable\"\ndescription = \"" + std::string(100, '.') + std::string(100, '[') +
                                      "\\\" ''' \\\"\\\"\\\" \" # " + std::string(100, '{'));
  EXPECT_EQ(Exit("check " + Write("quoted.toml", quoted)), 0) << LastErr();
  const std::string multiline = With(kCable, "name = \"cable\"",
                                     "name = \"cable\"\ndescription = '''\n" + std::string(100, '.') + "\n[[[[\n'''");
  EXPECT_EQ(Exit("check " + Write("multiline.toml", multiline)), 0) << LastErr();
}

TEST_F(HostileStudy, NamesThatLeaveTheResultsFolderAreRefused) {
  for (const char* name : {"..", ".", ".hidden", "a/b", ""}) {
    Refused(With(kCable, "name = \"cable\"", std::string("name = \"") + name + "\""), {"[study] name must be"});
  }
  Refused(With(kCable, "name = \"cable\"", "name = \"" + std::string(300, 'n') + "\""), {"1 to 200", "300 characters"});
}

TEST_F(HostileStudy, IpoptOptionsThatNameFilesOrCannotRunAreRefused) {
  const std::string ipopt = With(kCable, "backend = \"nlopt:LN_COBYLA\"", "backend = \"ipopt\"");
  Refused(With(ipopt, "max_evaluations = 300", "options = { output_file = \"/tmp/x.txt\" }"), {"'output_file'", "file"});
  Refused(With(ipopt, "max_evaluations = 300", "options = { option_file_name = \"/etc/x\" }"), {"'option_file_name'"});
  Refused(With(ipopt, "max_evaluations = 300", "options = { linear_solver = \"ma57\" }"), {"MUMPS only"});
  Refused(With(ipopt, "max_evaluations = 300", "options = { hessian_approximation = \"exact\" }"), {"limited-memory"});
  EXPECT_EQ(Exit("check " + Write("ok.toml", With(ipopt, "max_evaluations = 300", "options = { linear_solver = \"mumps\" }"))), 0)
      << LastErr();
}

TEST_F(HostileStudy, SettingsBeyondPhysicsAreRefusedAtTheirLine) {
  const std::string gh = kGradientsAndFailures;
  Refused(With(gh, "output = \"mu_max\"", "output = \"mu_max\"\nflexion_deg = [0.0, 1e300]"),
          {"hostile.toml:24:", "'flexion_deg'", "flexion must be within [-720, 720] deg, got 1e+300"});
  Refused(With(gh, "output = \"margin_deg\"", "output = \"margin_deg\"\nsearch_deg = [90.0, 1e300]"), {"'search_deg'"});
  Refused(With(gh, "output = \"margin_deg\"", "output = \"margin_deg\"\nmotion_range_rad = [0.0, 1e9]"),
          {"'motion_range_rad'", "within [-12.566"});
  Refused(With(kCable, "load_N = [150.0, 150.0]", "load_N = [1e308, 150.0]"), {"'load_N'", "within [0, 1000000] N"});
  // At the bound a setting is accepted: a 1 MN load box makes Ipopt (and COBYLA) end at once.
  const std::string big = With(With(kCable, "load_N = [150.0, 150.0]", "load_N = [1000000.0, 150.0]"),
                               "backend = \"nlopt:LN_COBYLA\"", "backend = \"ipopt\"");
  EXPECT_EQ(Exit("run " + Write("big.toml", big) + " --progress off --output-dir " + results().string()), 5) << LastErr();
}

// Sizes that multiply (nodes^3 poses, samples x slices rows) are bounded where they are
// declared, so that a study cannot ask for 10^24 poses or a table of 10^9 rows.
TEST_F(HostileStudy, SettingsThatMultiplyAreBounded) {
  Refused(With(kCable, "load_N = [150.0, 150.0]", "load_N = [150.0, 150.0]\nregion_nodes = 100000"),
          {"hostile.toml:26:", "region_nodes must be a whole number from 1 to 100, got 100000"});
  Refused(std::string(kCable) + "[[analysis]]\nkind = \"cable_robot.workspace\"\nsamples = 400000\n",
          {"samples x (slices + 1) must be at most 1000000 rows, got 400000 x 4"});
  Refused(std::string(kCable) + "[[analysis]]\nkind = \"cable_robot.orientation_range\"\ntheta_step_deg = 1e-300\n",
          {"theta_step must be within [0.01, 720] deg, got 1e-300"});
  Refused(std::string(kCable) + "[[analysis]]\nkind = \"cable_robot.workspace\"\nslices_deg = []\n",
          {"'slices_deg'", "a number or an array of numbers"});
  Refused(With(kCable, "load_N = [150.0, 150.0]", "load_N = [150.0, -1.0]"), {"load must be within [0, 1000000] N, got -1"});
  Refused(With(kCable, "load_N = [150.0, 150.0]", "load_N = [150.0, 150.0]\nregion_x_mm = [5.0, -5.0]"),
          {"region_x must be [lower, upper] with lower <= upper, got [5, -5]"});
}

// [run] is what rehabopt writes; a [run] sweep that the study does not bear out is refused,
// so that a summary never claims a sweep value the run did not use.
TEST_F(HostileStudy, ARunSweepMustBeWhatTheStudySets) {
  Refused(std::string(kCable) + "[run]\nsweep = { e_mm = 60.0 }\n", {"[run] sweep: 'e_mm' = 60 is not what this study sets"});
  Refused(std::string(kCable) + "[run]\nsweep = { mass_kg = 3.0 }\n", {"[run] sweep: 'mass_kg' = 3"});
  EXPECT_EQ(Exit("check " + Write("ok.toml", std::string(kCable) + "[run]\nsweep = { e_mm = 100.0 }\n")), 0) << LastErr();
}

TEST_F(HostileStudy, CountsAreRangeCheckedBeforeTheyAreNarrowed) {
  const std::string grid = With(kCable, "backend = \"nlopt:LN_COBYLA\"", "backend = \"grid\"");
  Refused(With(grid, "max_evaluations = 300", "grid_points = 4294967299"), {"'grid_points'", "[2, 1000000]"});
  Refused(With(kCable, "max_evaluations = 300", "max_evaluations = 4294967306"), {"'max_evaluations'", "[0, 1000000]"});
  const std::string sobol = With(kCable, "backend = \"nlopt:LN_COBYLA\"", "backend = \"sobol\"");
  Refused(With(sobol, "max_evaluations = 300", "designs = 4294967301"), {"'designs'", "[1, 1000000]"});
  Refused(With(kCable, "max_evaluations = 300", "max_evaluations = 300\nevaluation_retries = 1000"), {"[0, 100]"});
  // A grid of 10^9 nodes with "no limit", and one finer than any budget.
  Refused(With(grid, "max_evaluations = 300", "max_evaluations = 0\ngrid_points = 31623"),
          {"the grid has 1000014129 nodes, more than the limit of 1000000 evaluations"});
  Refused(With(With(grid, "lower = 400.0", "lower = 400.0\ngrid_step = 1e-300"), "max_evaluations = 300", ""),
          {"nodes, more than max_evaluations = 2000"});
  // What the run would refuse, check refuses: more starts or points than evaluations.
  const std::string multistart = With(kCable, "backend = \"nlopt:LN_COBYLA\"",
                                      "backend = \"multistart\"\nlocal = \"nlopt:LN_COBYLA\"\ndesigns = 400");
  Refused(multistart, {"400 starts are more than max_evaluations = 300"});
  Write("points.csv", "a_mm,b_mm\n500,500\n600,600\n700,700\n");
  const std::string points = With(kCable, "backend = \"nlopt:LN_COBYLA\"", "backend = \"points\"\npoints_file = \"points.csv\"");
  Refused(With(points, "max_evaluations = 300", "max_evaluations = 2"), {"3 points are more than max_evaluations = 2"});
  EXPECT_EQ(Exit("check " + Write("points_ok.toml", points)), 0) << LastErr();
}

TEST_F(HostileStudy, PointsFilesMustBeRegularAndBounded) {
  const std::string points = With(kCable, "backend = \"nlopt:LN_COBYLA\"", "backend = \"points\"\npoints_file = \"p.csv\"");
  fs::create_symlink("/dev/zero", dir_ / "p.csv");
  Refused(points, {"p.csv is not a regular file"});
  fs::remove(dir_ / "p.csv");
  {
    std::ofstream(dir_ / "p.csv") << "a_mm,b_mm\n";
  }
  fs::resize_file(dir_ / "p.csv", (64u << 20) + 1);  // sparse: no 64 MiB written
  Refused(points, {"has more than 67108864 bytes"});
}

TEST_F(HostileStudy, ParetoAndSweepSizesAreBoundedWithoutEnumerating) {
  const std::string two = With(kGradientsAndFailures, "[[solver]]\nbackend = \"nlopt:LD_SLSQP\"",
                               "[[objective]]\nevaluator = \"manipulability\"\noutput = \"mu_max\"\nsense = "
                               "\"maximize\"\n[[solver]]\nbackend = \"nlopt:LD_SLSQP\"");
  const std::string pareto = With(two, "[objective]", "[[objective]]");
  EXPECT_EQ(Exit("check " + Write("pareto.toml", pareto)), 0) << LastErr();
  Refused(pareto + "[pareto]\npoints = 1000000\n", {"'points'", "[2, 1000]"});
  const std::string three =
      With(pareto, "[[solver]]\nbackend = \"nlopt:LD_SLSQP\"",
           "[[objective]]\nevaluator = \"manipulability\"\noutput = \"min_abs_det\"\nsense = \"maximize\"\n[[solver]]\n"
           "backend = \"nlopt:LD_SLSQP\"");
  Refused(three + "[pareto]\npoints = 200\n", {"3 objectives with points = 200 make more than 10000 sub-problems"});
  Refused(three + "[pareto]\nmethod = \"epsilon_constraint\"\npoints = 101\n", {"more than 10000 sub-problems"});
  // Five keys of 10,000 values each: 10^20 studies, counted without wrapping or enumerating.
  std::string sweep = With(kCable, "t_min_N = 10.0\nt_max_N = 500.0\ne_mm = 100.0\nf_mm = 250.0\n", "");
  sweep += "[sweep]\n";
  for (const char* key : {"t_min_N", "t_max_N", "e_mm", "f_mm", "f_mm"}) {
    if (sweep.find(std::string(key) + " =") != std::string::npos) continue;
    sweep += std::string(key) + " = { from = 1.0, to = 10000.0, step = 1.0 }\n";
  }
  sweep = With(sweep, "lower = 90.0", "lower = 90.0");
  Refused(sweep, {"[sweep] makes more than 10000 studies"});
}

TEST_F(HostileStudy, SeedsAndThreadsOutOfRangeAreRefused) {
  const std::string file = Write("s.toml", kCable);
  for (const char* seed : {"-1", "9223372036854775808", "18446744073709551616", "1e3"}) {
    EXPECT_EQ(Exit("run " + file + " --progress off --output-dir " + results().string() + " --seed " + seed), 2) << seed;
  }
  EXPECT_EQ(Exit("run " + file + " --threads 100000 --output-dir " + results().string()), 2);
  EXPECT_NE(LastErr().find("256"), std::string::npos) << LastErr();
  EXPECT_EQ(Exit("batch " + file + " --jobs 100000 --output-dir " + results().string()), 2);
  EXPECT_FALSE(fs::exists(results())) << "a refused command must write nothing";
  EXPECT_EQ(Exit("run " + file + " --progress off --output-dir " + results().string() + " --seed 9223372036854775807"), 0)
      << LastErr();
}

TEST_F(HostileStudy, ADesignVariableWithoutWidthStillGetsAReport) {
  const std::string fixed = With(kCable, "name = \"b_mm\"\nlower = 400.0", "name = \"b_mm\"\nlower = 1500.0");
  ASSERT_EQ(Exit("run " + Write("fixed.toml", fixed) + " --progress off --results-dir " + (dir_ / "r").string()), 0)
      << LastErr();
  EXPECT_TRUE(fs::exists(dir_ / "r" / "report.html"));
}

}  // namespace
}  // namespace rehabopt
