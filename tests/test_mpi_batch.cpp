// `mpirun ... rehabopt batch`: the ranks give the optima and records of a local batch; a
// rank killed mid-run leaves a batch that `--resume` completes to the records of an
// uninterrupted run; a bad study file ends every rank with the error; the options that
// need mpirun say so without it.
#include <gtest/gtest.h>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <thread>
#include <tuple>

#include "cli_fixture.hpp"
#include "engine/files.hpp"
#include "study_text.hpp"

namespace {
namespace fs = std::filesystem;
using nlohmann::json;

class MpiBatch : public rehabopt_test::CliTest {
 protected:
  // Runs rehabopt under `mpirun -n ranks` (oversubscribed: more ranks than this machine's
  // cores), as root where the tests run as root. In the sanitizer build, LeakSanitizer
  // skips what Open MPI keeps (tests/lsan_mpi.supp); its libraries lack frame pointers, so
  // only the slow unwinder names them.
  void UnderMpirun(int ranks) {
    launcher_ = {REHABOPT_MPIEXEC, "--oversubscribe", "--bind-to", "none", "-n", std::to_string(ranks), "-x",
                 "LSAN_OPTIONS=suppressions=" + std::string(REHABOPT_SOURCE_DIR) +
                     "/tests/lsan_mpi.supp:fast_unwind_on_malloc=0:print_suppressions=0"};
    if (geteuid() == 0) launcher_.insert(launcher_.begin() + 1, "--allow-run-as-root");
  }
  void Locally() { launcher_.clear(); }

  // The process of `rank` of a job whose command line holds `command` and `study`; 0 when
  // there is none.
  static pid_t RankProcess(int rank, const std::string& command, const std::string& study) {
    for (const auto& p : fs::directory_iterator("/proc")) {
      std::ifstream env(p.path() / "environ");
      const std::string text((std::istreambuf_iterator<char>(env)), {});
      std::ifstream cmd(p.path() / "cmdline");
      const std::string line((std::istreambuf_iterator<char>(cmd)), {});
      if (text.find("OMPI_COMM_WORLD_RANK=" + std::to_string(rank) + '\0') != std::string::npos &&
          line.find(study) != std::string::npos && line.find(command + '\0') != std::string::npos) {
        return std::stoi(p.path().filename().string());
      }
    }
    return 0;
  }

  // Kills rank 1 of the job that `mpirun` runs (`command` on `study`) and waits for mpirun,
  // which must report the lost rank.
  static void KillRankOne(pid_t mpirun, const std::string& command, const std::string& study) {
    const pid_t rank1 = RankProcess(1, command, study);
    ASSERT_GT(rank1, 0) << "rank 1 not found";
    kill(rank1, SIGKILL);
    int status = 0;
    waitpid(mpirun, &status, 0);
    EXPECT_FALSE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "mpirun must report the lost rank";
  }

  // Runs `study` under mpirun -n 3 (1 thread per rank) into `folder`, kills rank 1 once the
  // record holds `rows` evaluations, and says how many it kept.
  void RunKillingRankOne(const std::string& study, const fs::path& folder, int rows, int& kept) {
    UnderMpirun(3);
    const pid_t mpirun = Spawn({"run", study, "--threads", "1", "--progress", "off", "--results-dir", folder.string()});
    rehabopt_test::WaitForRows(folder, rows);
    ASSERT_NO_FATAL_FAILURE(KillRankOne(mpirun, "run", study));
    kept = rehabopt_test::CountRows(folder, "evaluations");
    EXPECT_GE(kept, rows);
  }

  // Each entry's name -> its results folder, from a batch's manifest.
  static std::map<std::string, fs::path> Folders(const fs::path& batch, const json& manifest) {
    std::map<std::string, fs::path> out;
    for (const json& e : manifest["entries"]) out[e["name"]] = rehabopt_test::EntryDir(batch, e);
    return out;
  }
};

TEST_F(MpiBatch, ThreeRanksGiveTheOptimaAndRecordsOfALocalBatch) {
  const std::string args = Study("cable_attachment_sweep.toml") + " " + Study("exo_gh_target.toml") + " " +
                           Study("exo_gh_paper.toml") + " --threads 1 --format json";
  UnderMpirun(3);
  ASSERT_EQ(Exit("batch " + args + " --output-dir " + (dir_ / "mpi").string()), 0) << LastErr();
  EXPECT_NE(LastErr().find("over 3 MPI ranks"), std::string::npos) << LastErr();
  EXPECT_NE(LastErr().find("3 ranks x 1 at a time x 1 thread each = 3 of"), std::string::npos) << LastErr();
  const fs::path mpi_folder = BatchFolder();
  const json mpi = rehabopt::ReadJsonFile(mpi_folder / "batch.json");
  EXPECT_EQ(json::parse(LastOut()), mpi);  // --format json prints the manifest, once
  EXPECT_TRUE(fs::exists(BatchFolder() / "report.html"));
  Locally();
  ASSERT_EQ(Exit("batch " + args + " --jobs 2 --output-dir " + (dir_ / "local").string()), 0) << LastErr();
  const fs::path local_folder = BatchFolder();
  const json local = rehabopt::ReadJsonFile(local_folder / "batch.json");

  EXPECT_EQ(mpi["ranks"], 3);
  EXPECT_EQ(local["ranks"], 1);
  ASSERT_EQ(mpi["entries"].size(), 5u);
  std::set<int> ranks_used;
  for (const json& e : mpi["entries"]) {
    EXPECT_EQ(e["exit_code"], 0) << e.dump();
    ASSERT_TRUE(e.contains("rank") && e.contains("host")) << e.dump();
    ranks_used.insert(e["rank"].get<int>());
  }
  EXPECT_EQ(ranks_used, (std::set<int>{0, 1, 2}));  // five entries: each rank took at least one
  const auto local_folders = Folders(local_folder, local);
  for (const auto& [name, folder] : Folders(mpi_folder, mpi)) {
    ASSERT_TRUE(local_folders.count(name)) << name;
    const fs::path other = local_folders.at(name);
    EXPECT_EQ(rehabopt_test::Optima(rehabopt::ReadJsonFile(folder / "summary.json")),
              rehabopt_test::Optima(rehabopt::ReadJsonFile(other / "summary.json")))
        << name;
    for (const char* table : {"history", "evaluations"}) {
      EXPECT_EQ(rehabopt_test::ComparableRecord(folder, table), rehabopt_test::ComparableRecord(other, table))
          << name << " " << table;
    }
  }
}

// Three slow studies, one per rank; rank 1 is killed while all three run. mpirun ends the
// job; the manifest keeps what finished; a local `batch --resume` completes the rest, and
// every record equals that of the same study run without a stop.
TEST_F(MpiBatch, AKilledRankEndsTheBatchAndResumeGivesTheUninterruptedRecords) {
  const std::string study =
      Write("slow.toml", rehabopt::study_text::CableAreaGrid("slow", "[sweep]\ne_mm = [90.0, 100.0, 110.0]", 25.0, 100000));

  const fs::path results = dir_ / "results";
  UnderMpirun(3);
  const pid_t mpirun = Spawn({"batch", study, "--threads", "1", "--output-dir", results.string()});
  // Every point has a record (each rank runs one), then rank 1's process is killed.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  auto all_recording = [&] {
    int recording = 0;
    if (!fs::exists(results / "batch")) return false;
    for (const auto& batch : fs::directory_iterator(results / "batch")) {
      for (const char* point : {"slow.e_mm-90", "slow.e_mm-100", "slow.e_mm-110"}) {
        recording += rehabopt_test::CountRows(batch.path() / "runs" / point, "evaluations") > 0 ? 1 : 0;
      }
    }
    return recording == 3;
  };
  while (!all_recording() && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ASSERT_TRUE(all_recording()) << LastErr();
  ASSERT_NO_FATAL_FAILURE(KillRankOne(mpirun, "batch", study));
  const fs::path folder = results / "batch" / fs::directory_iterator(results / "batch")->path().filename();
  const json killed = rehabopt::ReadJsonFile(folder / "batch.json");
  ASSERT_EQ(killed["entries"].size(), 3u);
  int unfinished = 0;
  for (const json& e : killed["entries"]) unfinished += e.contains("exit_code") && e["exit_code"] == 0 ? 0 : 1;
  EXPECT_GE(unfinished, 1);  // rank 1's study at least

  Locally();
  // The killed rank's study stops within a second of losing its parent (then its folder is
  // free again); the resume waits for nothing else.
  std::this_thread::sleep_for(std::chrono::seconds(2));
  ASSERT_EQ(Exit("batch --resume " + folder.string() + " --threads 1"), 0) << LastErr();
  const json resumed = rehabopt::ReadJsonFile(folder / "batch.json");
  for (const json& e : resumed["entries"]) {
    EXPECT_EQ(e["exit_code"], 0) << e.dump();
    const fs::path whole = dir_ / ("whole-" + std::to_string(e["sweep_point"].get<int>()));
    ASSERT_EQ(Exit("run " + study + " --sweep-point " + std::to_string(e["sweep_point"].get<int>()) +
                   " --threads 1 --progress off --results-dir " + whole.string()),
              0)
        << LastErr();
    const fs::path batched = rehabopt_test::EntryDir(folder, e);
    for (const char* table : {"history", "evaluations"}) {
      EXPECT_EQ(rehabopt_test::ComparableRecord(batched, table), rehabopt_test::ComparableRecord(whole, table))
          << e["name"] << " " << table;
    }
  }
}

TEST_F(MpiBatch, ABadStudyFileEndsEveryRankWithTheError) {
  const std::string bad = Write("bad.toml", "[study]\nname = \"bad\"\n[problem]\nkind = \"no_such_problem\"\n");
  UnderMpirun(3);
  const auto result = Run("batch " + bad + " " + Study("exo_gh_paper.toml") + " --output-dir " + results().string());
  EXPECT_EQ(result.exit_code, 2) << result.err;
  EXPECT_NE(result.err.find(bad + ":4:"), std::string::npos) << result.err;
  EXPECT_FALSE(fs::exists(results())) << "nothing is written before every file is good";
}

TEST_F(MpiBatch, WhatNeedsMpirunSaysSoWithoutIt) {
  EXPECT_EQ(Exit("batch " + Study("exo_gh_paper.toml") + " --jobs-per-rank 2 --output-dir " + results().string()), 2);
  EXPECT_NE(LastErr().find("--jobs-per-rank: is for a batch under mpirun"), std::string::npos) << LastErr();
  UnderMpirun(2);
  EXPECT_NE(Exit("batch " + Study("exo_gh_paper.toml") + " --jobs 2 --output-dir " + results().string()), 0);
  EXPECT_NE(LastErr().find("--jobs-per-rank"), std::string::npos) << LastErr();
  EXPECT_FALSE(fs::exists(results()));
}

// A grid and an LHS sample of a Monte-Carlo objective: under mpirun their points are
// computed on every rank. The record is the record of one rank, value for value.
const std::string kSampledStudy = rehabopt::study_text::CableAreaGrid(
    "sampled", "e_mm = 100.0", 10.0, 100000, "[[solver]]\nbackend = \"grid\"\n[[solver]]\nbackend = \"lhs\"\ndesigns = 40\n");

TEST_F(MpiBatch, ARunOnThreeRanksRecordsWhatOneRankRecords) {
  const std::string study = Write("sampled.toml", kSampledStudy);
  const fs::path one = dir_ / "one", three = dir_ / "three";
  ASSERT_EQ(Exit("run " + study + " --threads 1 --progress off --format json --results-dir " + one.string()), 0)
      << LastErr();
  const json single = json::parse(LastOut());
  UnderMpirun(3);
  ASSERT_EQ(Exit("run " + study + " --threads 1 --progress off --format json --results-dir " + three.string()), 0)
      << LastErr();
  EXPECT_NE(LastErr().find("samples over 3 MPI ranks"), std::string::npos) << LastErr();
  EXPECT_NE(LastErr().find("141 sampled points spread"), std::string::npos) << LastErr();
  const json spread = json::parse(LastOut());
  EXPECT_EQ(rehabopt_test::Optima(spread), rehabopt_test::Optima(single));
  EXPECT_EQ(spread["record"]["computed"], 141);
  for (const char* table : {"history", "evaluations"}) {
    EXPECT_EQ(rehabopt_test::ComparableRecord(three, table), rehabopt_test::ComparableRecord(one, table)) << table;
  }
  // A study without Monte-Carlo evaluators and an optimiser: on rank 0 alone, with the same result.
  const std::string target = Study("exo_gh_target.toml");
  ASSERT_EQ(Exit("run " + target + " --progress off --format json --results-dir " + (dir_ / "t3").string()), 0)
      << LastErr();
  const json target_spread = json::parse(LastOut());
  Locally();
  ASSERT_EQ(Exit("run " + target + " --progress off --format json --results-dir " + (dir_ / "t1").string()), 0)
      << LastErr();
  EXPECT_EQ(rehabopt_test::Optima(target_spread), rehabopt_test::Optima(json::parse(LastOut())));
}

// Ctrl-C at mpirun stops every rank; the run resumes under mpirun to the record of a run
// that was never stopped. Open MPI's mpirun passes a Ctrl-C on as SIGTERM a second later
// (SIGKILL a second after that): from its first row until every rank has had the stop,
// the test holds the record's write lock, so that rank 0 cannot record (nor the run end)
// before the stop lands, however fast this build is. The record waits up to 5 s for a lock.
TEST_F(MpiBatch, AnInterruptedRunOnThreeRanksResumesToTheUninterruptedRecord) {
  const std::string study = Write("sampled.toml", kSampledStudy + "[[solver]]\nbackend = \"sobol\"\ndesigns = 256\n");
  const fs::path whole = dir_ / "whole", stopped = dir_ / "stopped";
  ASSERT_EQ(Exit("run " + study + " --threads 1 --progress off --results-dir " + whole.string()), 0) << LastErr();
  UnderMpirun(3);
  const pid_t mpirun = Spawn({"run", study, "--threads", "1", "--progress", "off", "--results-dir", stopped.string()});
  rehabopt_test::WaitForRows(stopped, 1);
  {
    const rehabopt_test::RecordWriteLock lock(stopped);
    EXPECT_LT(rehabopt_test::CountRows(stopped, "evaluations"), 397) << "the run ended before the lock";
    kill(mpirun, SIGINT);
    EXPECT_TRUE(rehabopt_test::WaitForText(dir_ / "err", "stopping after the current evaluations", 3, 4))
        << rehabopt_test::Slurp(dir_ / "err");
  }
  int status = 0;
  waitpid(mpirun, &status, 0);
  const int kept = rehabopt_test::CountRows(stopped, "evaluations");
  EXPECT_GE(kept, 1);
  EXPECT_LT(kept, 397) << "the run ended before it was stopped";
  ASSERT_EQ(Exit("run --resume " + stopped.string() + " --progress off"), 0) << LastErr();
  for (const char* table : {"history", "evaluations"}) {
    const json resumed = rehabopt_test::ComparableRecord(stopped, table), uninterrupted =
                                                                              rehabopt_test::ComparableRecord(whole, table);
    if (std::string(table) == "history") {
      EXPECT_EQ(resumed, uninterrupted);
    } else {  // the same evaluations; the order in which they finished is the resume's
      std::multiset<std::string> a, b;
      for (const json& r : resumed) a.insert(r.dump());
      for (const json& r : uninterrupted) b.insert(r.dump());
      EXPECT_EQ(a, b);
    }
  }
}

// An optimiser's designs, one at a time: every rank computes its share of each Monte-Carlo
// sum and rank 0 puts the shares together in their order, so the record is that of one
// rank on any number of threads, bit for bit. Both kinds of sum: event counts
// (workspace_area) and chunk tallies that hold floating-point sums (compatibility, over a
// population of people).
const std::string kCobylaStudy = rehabopt::study_text::CableAreaGrid(
    "cobyla", "e_mm = 100.0", 10.0, 100000, "[[solver]]\nbackend = \"nlopt:LN_COBYLA\"\nmax_evaluations = 12\n");

TEST_F(MpiBatch, MonteCarloSamplesSharedByThreeRanksGiveTheValuesOfOneRank) {
  fs::create_directories(dir_ / "populations");
  fs::copy_file(Study("populations/gbt10000_1988.csv"), dir_ / "populations/gbt10000_1988.csv");
  const std::string people = Write("people.toml", "[study]\nname = \"people\"\n" + rehabopt::study_text::kArmProblem + R"(
[[design]]
name = "upper_arm_adjustment_mm"
lower = 0.0
upper = 60.0
initial = 30.0
[objective]
evaluator = "compatibility"
output = "worst_smooth"
sense = "maximize"
samples = 3000
population_file = "populations/gbt10000_1988.csv"
[[solver]]
backend = "nlopt:LN_COBYLA"
max_evaluations = 6
)");
  // The cable study's best is checked on 10x the samples ([verification]), together too.
  const std::string cable = Write("cobyla.toml", kCobylaStudy + "[verification]\nsamples_factor = 10\n");
  for (const auto& [study, evaluations, together] : {std::tuple{cable, 12, 13}, std::tuple{people, 6, 6}}) {
    const fs::path one = dir_ / (fs::path(study).stem().string() + "-1"), three = dir_ / (fs::path(study).stem().string() + "-3");
    const std::string options = " --progress off --format json --results-dir ";
    Locally();
    ASSERT_EQ(Exit("run " + study + " --threads 2" + options + one.string()), 0) << LastErr();
    const json single = json::parse(LastOut());
    ASSERT_EQ(single["points"].size(), together == evaluations ? 1u : 2u);
    UnderMpirun(3);
    ASSERT_EQ(Exit("run " + study + " --threads 1" + options + three.string()), 0) << LastErr();
    EXPECT_NE(LastErr().find(std::to_string(together) + " designs evaluated together"), std::string::npos) << LastErr();
    EXPECT_EQ(json::parse(LastOut())["points"], single["points"]);  // the optimum, and its check at 10x samples
    for (const char* table : {"history", "evaluations"}) {
      const json shared = rehabopt_test::ComparableRecord(three, table);
      EXPECT_EQ(shared.size(), static_cast<std::size_t>(evaluations)) << table;
      EXPECT_EQ(shared, rehabopt_test::ComparableRecord(one, table)) << study << " " << table;
    }
  }
}

// Rank 1 killed while the ranks share an evaluation: rank 0 drops that evaluation unrecorded
// and ends the run as interrupted; a resume on one rank gives the uninterrupted record.
TEST_F(MpiBatch, ARankKilledInASharedEvaluationLeavesARecordThatResumesToTheUninterruptedOne) {
  const std::string study = Write("cobyla.toml", rehabopt::study_text::Replace(
      rehabopt::study_text::Replace(kCobylaStudy, "samples = 100000", "samples = 400000"), "max_evaluations = 12",
      "max_evaluations = 40"));
  const fs::path whole = dir_ / "whole", killed = dir_ / "killed";
  ASSERT_EQ(Exit("run " + study + " --threads 2 --progress off --results-dir " + whole.string()), 0) << LastErr();
  int kept = 0;
  ASSERT_NO_FATAL_FAILURE(RunKillingRankOne(study, killed, 3, kept));
  EXPECT_LT(kept, 40) << "the run ended before the rank was killed";
  Locally();
  ASSERT_EQ(Exit("run --resume " + killed.string() + " --threads 1 --progress off"), 0) << LastErr();
  for (const char* table : {"history", "evaluations"}) {
    EXPECT_EQ(rehabopt_test::ComparableRecord(killed, table), rehabopt_test::ComparableRecord(whole, table)) << table;
  }
}

// A multi-start of `starts` Sobol starts (COBYLA) on the cable robot's workspace area.
std::string MultiStartStudy(int starts, int samples, int max_evaluations) {
  return rehabopt::study_text::CableAreaGrid("starts", "e_mm = 100.0", 10.0, samples,
                                             "[[solver]]\nbackend = \"multistart\"\nlocal = \"nlopt:LN_COBYLA\"\n"
                                             "starts = \"sobol\"\ndesigns = " + std::to_string(starts) +
                                                 "\nmax_evaluations = " + std::to_string(max_evaluations) + "\n");
}

// The distinct rows of a record's table. Starts solved at once (threads or ranks) may each
// compute a design that both reach, where one after the other the second is served: the
// rows repeat, with equal values.
std::set<std::string> DistinctRows(const fs::path& results, const std::string& table) {
  std::set<std::string> rows;
  for (const json& r : rehabopt_test::ComparableRecord(results, table)) rows.insert(r.dump());
  return rows;
}

// The starts go to the ranks when there are at least as many as ranks; with fewer, each
// design of the starts is evaluated by the ranks together. Either way: one rank's record.
TEST_F(MpiBatch, MultiStartStartsHandedToThreeRanksGiveTheRecordOfOneRank) {
  for (const auto& [starts, handed_out] : {std::pair{6, true}, std::pair{2, false}}) {
    const std::string study = Write("starts" + std::to_string(starts) + ".toml", MultiStartStudy(starts, 100000, 36));
    const fs::path one = dir_ / ("one" + std::to_string(starts)), three = dir_ / ("three" + std::to_string(starts));
    const std::string options = " --progress off --format json --results-dir ";
    Locally();
    ASSERT_EQ(Exit("run " + study + " --threads 2" + options + one.string()), 0) << LastErr();
    const json single = json::parse(LastOut());
    UnderMpirun(3);
    ASSERT_EQ(Exit("run " + study + " --threads 1" + options + three.string()), 0) << LastErr();
    const json shared = json::parse(LastOut());
    // Rank 0 hands one start to each other rank at once: both solve at least one.
    const std::size_t at = LastErr().find(" multi-start starts solved on other ranks");
    ASSERT_NE(at, std::string::npos) << LastErr();
    const int solved_elsewhere = std::stoi(LastErr().substr(LastErr().rfind(' ', at - 1) + 1));
    EXPECT_EQ(solved_elsewhere >= 2, handed_out) << LastErr();
    EXPECT_EQ(solved_elsewhere == 0, !handed_out) << LastErr();
    EXPECT_EQ(LastErr().find(" 0 designs evaluated together") != std::string::npos, handed_out) << LastErr();
    EXPECT_EQ(shared["points"], single["points"]);
    EXPECT_EQ(shared["runs"][0]["starts"], single["runs"][0]["starts"]);
    EXPECT_EQ(rehabopt_test::ComparableRecord(three, "history"), rehabopt_test::ComparableRecord(one, "history"));
    EXPECT_EQ(rehabopt_test::CountRows(three, "history"), 36);
    EXPECT_EQ(DistinctRows(three, "evaluations"), DistinctRows(one, "evaluations"));
  }
}

// Rank 1 killed while the ranks solve starts: what had finished is in the record, and a
// resume under mpirun (the other ranks asking rank 0's record) completes it to the record
// of an uninterrupted run.
TEST_F(MpiBatch, ARankKilledWhileSolvingStartsLeavesARecordThatAResumeUnderMpirunCompletes) {
  const std::string study = Write("starts.toml", MultiStartStudy(6, 1000000, 36));
  const fs::path whole = dir_ / "whole", killed = dir_ / "killed";
  ASSERT_EQ(Exit("run " + study + " --threads 2 --progress off --format json --results-dir " + whole.string()), 0)
      << LastErr();
  const json uninterrupted = json::parse(LastOut());
  int kept = 0;
  ASSERT_NO_FATAL_FAILURE(RunKillingRankOne(study, killed, 4, kept));
  EXPECT_LT(kept, rehabopt_test::CountRows(whole, "evaluations")) << "the run ended before the rank was killed";
  std::set<double> recorded;  // the designs the killed run computed
  for (const json& r : rehabopt_test::ComparableRecord(killed, "evaluations")) recorded.insert(r["b_mm"].get<double>());
  ASSERT_EQ(Exit("run --resume " + killed.string() + " --threads 1 --progress off --format json"), 0) << LastErr();
  EXPECT_EQ(json::parse(LastOut())["points"], uninterrupted["points"]);
  // Served again, wherever their start was solved this time: none computed twice.
  const json rows = rehabopt_test::ComparableRecord(killed, "evaluations");
  for (std::size_t i = static_cast<std::size_t>(kept); i < rows.size(); ++i) {
    EXPECT_EQ(recorded.count(rows[i]["b_mm"].get<double>()), 0u) << rows[i].dump();
  }
  EXPECT_EQ(rehabopt_test::ComparableRecord(killed, "history"), rehabopt_test::ComparableRecord(whole, "history"));
  EXPECT_EQ(DistinctRows(killed, "evaluations"), DistinctRows(whole, "evaluations"));
}

// exo_gh_optimal's problem with an SLSQP multi-start (analytic gradients): the starts'
// Jacobians go to rank 0's record with their values, and a resume under mpirun serves every
// evaluation back from it, gradients included, computing none.
TEST_F(MpiBatch, AMultiStartWithGradientsResumedUnderMpirunIsServedWholeFromTheRecord) {
  const std::string shipped = rehabopt_test::Slurp(Study("exo_gh_optimal.toml"));
  const std::string study = Write("slsqp.toml", shipped.substr(0, shipped.find("[[solver]]")) +
                                                    "[[solver]]\nbackend = \"multistart\"\nlocal = \"nlopt:LD_SLSQP\"\n"
                                                    "starts = \"sobol\"\ndesigns = 16\nmax_evaluations = 1600\n");
  const fs::path one = dir_ / "one", three = dir_ / "three";
  const std::string options = " --progress off --format json";
  ASSERT_EQ(Exit("run " + study + " --threads 2" + options + " --results-dir " + one.string()), 0) << LastErr();
  const json single = json::parse(LastOut());
  UnderMpirun(3);
  ASSERT_EQ(Exit("run " + study + " --threads 1" + options + " --results-dir " + three.string()), 0) << LastErr();
  ASSERT_EQ(Exit("run --resume " + three.string() + " --threads 1" + options), 0) << LastErr();
  const json resumed = json::parse(LastOut());
  EXPECT_EQ(resumed["record"]["computed"], 0);
  EXPECT_EQ(resumed["points"], single["points"]);
  EXPECT_EQ(rehabopt_test::ComparableRecord(three, "history"), rehabopt_test::ComparableRecord(one, "history"));
  int gradients = 0;
  for (const json& r : rehabopt_test::ComparableRecord(three, "evaluations")) gradients += r["gradient"].get<int>();
  EXPECT_GT(gradients, 16);
}

}  // namespace
