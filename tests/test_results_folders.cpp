// What a resume, an export and a report may do to results folders (the third reliability
// pass): a resume that cannot continue the run exactly is refused, saying why; nothing
// overwrites a folder's own files, a device or a FIFO; a record is read only as a regular
// file, read-only, and in bounded memory; a manifest cannot send a resume elsewhere.
#include <gtest/gtest.h>

#include <signal.h>
#include <sqlite3.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/file.h>
#include <sys/wait.h>
#include <fcntl.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "cli_fixture.hpp"
#include "engine/files.hpp"
#include "engine/study.hpp"
#include "study_text.hpp"

namespace rehabopt {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;
using rehabopt_test::Slurp;

#if defined(__has_feature)
#if __has_feature(address_sanitizer)
#define REHABOPT_TEST_ASAN 1
#endif
#endif
#if defined(__SANITIZE_ADDRESS__) || defined(REHABOPT_TEST_ASAN)
constexpr bool kAddressSanitizer = true;
#else
constexpr bool kAddressSanitizer = false;
#endif

// A stochastic search over b (ISRES: the designs it evaluates depend on the seed), as a
// [sweep] of three studies: about 0.2 s each.
const std::string kSeededSweep = study_text::CableAreaGrid(
    "seeded", "[sweep]\ne_mm = [90.0, 100.0, 110.0]", 100.0, 20000,
    "[[solver]]\nbackend = \"nlopt:GN_ISRES\"\nmax_evaluations = 20\n");

// The GH joint on a points file: its designs come from the file.
std::string OnPoints() {
  return study_text::Replace(study_text::kGhGrid, "backend = \"grid\"\n",
                             "backend = \"points\"\npoints_file = \"points.csv\"\n");
}

class ResultsFolders : public rehabopt_test::CliTest {
 protected:
  // A finished run of OnPoints() in dir_/run, on four designs.
  fs::path PointsRun() {
    Write("points.csv", "alpha_deg,beta_deg\n10,20\n20,30\n30,45\n40,50\n");
    const fs::path run = dir_ / "run";
    EXPECT_EQ(Exit("run " + Write("points.toml", OnPoints()) + " --progress off --results-dir " + run.string()), 0)
        << LastErr();
    return run;
  }
  // A batch of kSeededSweep under `out`, stopped with Ctrl-C once its first study has a
  // record (the other two have not started): its batch folder.
  fs::path StopBatchDuringFirstStudy(const fs::path& out, std::vector<std::string> extra = {}) {
    std::vector<std::string> args{"batch", Write("seeded.toml", kSeededSweep), "--jobs", "1", "--threads", "1",
                                  "--output-dir", out.string()};
    args.insert(args.end(), extra.begin(), extra.end());
    const pid_t pid = Spawn(args);
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
    fs::path batch;
    while (std::chrono::steady_clock::now() < deadline) {
      if (fs::exists(out / "batch")) {
        for (const auto& d : fs::directory_iterator(out / "batch")) batch = d.path();
      }
      if (!batch.empty() && rehabopt_test::CountRows(batch / "runs" / "seeded.e_mm-90", "evaluations") > 0) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    kill(pid, SIGINT);
    int status = 0;
    waitpid(pid, &status, 0);
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 130) << LastErr();
    return batch;
  }
  // Each entry's evaluations, without wall times, by name.
  static std::map<std::string, json> Records(const fs::path& batch) {
    std::map<std::string, json> out;
    const json manifest = ReadJsonFile(batch / "batch.json");
    for (const json& e : manifest["entries"]) {
      out[e["name"]] = rehabopt_test::ComparableRecord(rehabopt_test::EntryDir(batch, e), "evaluations");
    }
    return out;
  }
};

TEST_F(ResultsFolders, ABatchResumeKeepsTheBatchSeedAndEqualsTheUninterruptedBatch) {
  const std::string study = Write("seeded.toml", kSeededSweep);
  ASSERT_EQ(Exit("batch " + study + " --jobs 1 --threads 1 --seed 7 --output-dir " + (dir_ / "whole").string()), 0)
      << LastErr();
  const fs::path whole_batch = BatchFolder();
  const std::map<std::string, json> whole = Records(whole_batch);
  ASSERT_EQ(whole.size(), 3u);
  for (const auto& [name, rows] : whole) {
    EXPECT_FALSE(rows.empty()) << name;
    const std::string resolved = Slurp(whole_batch / "runs" / name / "study.resolved.toml");
    EXPECT_NE(resolved.find("[study]\nname = \"" + name + "\"\nseed = 7\n"), std::string::npos)
        << resolved.substr(0, 200);
  }
  // The seed matters: the study's own seed makes other designs.
  ASSERT_EQ(Exit("run " + study + " --sweep-point 0 --threads 1 --progress off --results-dir " + (dir_ / "own").string()),
            0);
  EXPECT_NE(rehabopt_test::ComparableRecord(dir_ / "own", "evaluations"), whole.at("seeded.e_mm-90"));

  const fs::path batch = StopBatchDuringFirstStudy(dir_ / "stopped", {"--seed", "7"});
  const json stopped = ReadJsonFile(batch / "batch.json");
  EXPECT_EQ(stopped["seed"], 7);
  ASSERT_FALSE(stopped["entries"][2].contains("exit_code"));  // never started

  EXPECT_EQ(Exit("batch --resume " + batch.string() + " --seed 8"), 2);  // a resume keeps the batch's seed
  EXPECT_NE(LastErr().find("contradicts the batch being resumed, which runs with --seed 7"), std::string::npos)
      << LastErr();
  ASSERT_EQ(Exit("batch --resume " + batch.string()), 0) << LastErr();
  EXPECT_EQ(Records(batch), whole);
}

TEST_F(ResultsFolders, AResumeRefusesInputFilesThatChanged) {
  const fs::path run = PointsRun();
  ASSERT_EQ(rehabopt_test::CountRows(run, "evaluations"), 4);
  ASSERT_EQ(Exit("run --resume " + run.string() + " --progress off"), 0) << LastErr();  // unchanged: served
  Write("points.csv", "alpha_deg,beta_deg\n10,20\n20,30\n30,45\n40,51\n");
  EXPECT_EQ(Exit("run --resume " + run.string() + " --progress off"), 2);
  EXPECT_NE(LastErr().find("the input file " + (dir_ / "points.csv").string() + " changed after the run started"),
            std::string::npos)
      << LastErr();
  EXPECT_EQ(rehabopt_test::CountRows(run, "evaluations"), 4);  // nothing recomputed beside the old rows

  // A batch checks the study files and their inputs of every entry still to run.
  const fs::path batch = StopBatchDuringFirstStudy(results());
  ASSERT_FALSE(ReadJsonFile(batch / "batch.json")["entries"][2].contains("exit_code"));
  const std::string study = Write("seeded.toml", kSeededSweep + "# edited\n");
  EXPECT_EQ(Exit("batch --resume " + batch.string()), 2);
  EXPECT_NE(LastErr().find(study + " changed since the batch"), std::string::npos) << LastErr();
}

TEST_F(ResultsFolders, AResumeRefusesWhatItCannotHonour) {
  const fs::path run = PointsRun();
  const std::string other = Study("exo_gh_paper.toml");
  EXPECT_EQ(Exit("run " + other + " --resume " + run.string()), 2);
  EXPECT_NE(LastErr().find("is resumed from its own study.resolved.toml; drop " + other), std::string::npos) << LastErr();
  EXPECT_EQ(Exit("run --resume " + run.string() + " --sweep-point 0"), 2);
  EXPECT_NE(LastErr().find("--sweep-point: cannot be combined with --resume DIR"), std::string::npos) << LastErr();
  EXPECT_EQ(Exit("run --resume " + run.string() + " --output-dir " + (dir_ / "elsewhere").string()), 2);
  EXPECT_FALSE(fs::exists(dir_ / "elsewhere"));
  // A bare --resume looks under --output-dir, for the study of --sweep-point.
  const std::string study = Write("seeded.toml", kSeededSweep);
  ASSERT_EQ(Exit("run " + study + " --sweep-point 1 --progress off --output-dir " + results().string()), 0) << LastErr();
  ASSERT_EQ(Exit("run " + study + " --sweep-point 1 --resume --progress off --output-dir " + results().string()), 0)
      << LastErr();
  EXPECT_NE(LastErr().find("resuming " + (results() / "seeded.e_mm-100").string()), std::string::npos) << LastErr();
  EXPECT_EQ(Exit("batch --resume " + run.string() + " --output-dir " + (dir_ / "elsewhere").string()), 2);
}

TEST_F(ResultsFolders, SweepNamesAreDistinctAndValidForEveryValue) {
  const auto names = [&](const std::string& sweep) {
    std::vector<std::string> out;
    for (const rehabopt::Study& s : LoadStudies(Write("s.toml", study_text::CableAreaGrid("s", sweep, 100.0, 1000)))) {
      out.push_back(s.name);
    }
    return out;
  };
  EXPECT_EQ(names("[sweep]\ne_mm = [100.0, 100.0001]"),
            (std::vector<std::string>{"s.e_mm-100", "s.e_mm-100.0001"}));
  EXPECT_EQ(names("[sweep]\ne_mm = [100.0, 100.00000000000001]"),
            (std::vector<std::string>{"s.e_mm-100", "s.e_mm-100.00000000000001"}));
  EXPECT_EQ(names("e_mm = 100.0\n[sweep.solver]\nmax_evaluations = [500000, 1000000]"),
            (std::vector<std::string>{"s.solver.max_evaluations-500000", "s.solver.max_evaluations-1000000"}));
  EXPECT_EQ(names("[sweep]\ne_mm = [1e-07, 1.5e-07]"), (std::vector<std::string>{"s.e_mm-1e-07", "s.e_mm-1.5e-07"}));
  const std::string twice = Write("twice.toml", study_text::CableAreaGrid("s", "[sweep]\ne_mm = [100.0, 100.0]", 100.0, 1000));
  EXPECT_EQ(Exit("check " + twice), 2);
  EXPECT_NE(LastErr().find("[sweep] e_mm: the value 100 is listed twice"), std::string::npos) << LastErr();
}

TEST_F(ResultsFolders, AResultsFileThatCannotBeWrittenLeavesASummaryThatSaysSo) {
  const fs::path run = PointsRun();
  // evaluations.csv cannot be replaced (a folder stands in its place): the run ends with
  // exit code 1, and its summary says so and names no CSV.
  fs::remove(run / "evaluations.csv");
  fs::create_directory(run / "evaluations.csv");
  EXPECT_EQ(Exit("run --resume " + run.string() + " --progress off"), 1);
  EXPECT_NE(LastErr().find("evaluations.csv: exists and is not a regular file"), std::string::npos) << LastErr();
  const json summary = ReadJsonFile(run / "summary.json");
  EXPECT_EQ(summary["exit_code"], 1);
  EXPECT_TRUE(summary["record"]["csv"].is_null()) << summary["record"].dump();
  fs::remove(run / "evaluations.csv");
  ASSERT_EQ(Exit("run --resume " + run.string() + " --progress off"), 0) << LastErr();
  EXPECT_EQ(ReadJsonFile(run / "summary.json")["record"]["csv"], "evaluations.csv");
  EXPECT_TRUE(fs::is_regular_file(run / "evaluations.csv"));
}

TEST_F(ResultsFolders, NothingOverwritesAFoldersOwnFilesADeviceOrAFifo) {
  const fs::path run = PointsRun();
  const std::string record_before = Slurp(run / "record.sqlite");
  for (const char* own : {"record.sqlite", "study.resolved.toml", "summary.json", "new.csv"}) {
    EXPECT_EQ(Exit("export " + run.string() + " --output " + (run / own).string()), 2) << own;
    EXPECT_NE(LastErr().find("inside the results folder " + fs::canonical(run).string()), std::string::npos) << LastErr();
  }
  EXPECT_EQ(Exit("report " + run.string() + " --output " + (run / "summary.json").string()), 2);
  EXPECT_EQ(Slurp(run / "record.sqlite"), record_before);
  EXPECT_EQ(Exit("run --resume " + run.string() + " --progress off"), 0) << LastErr();  // still resumable
  EXPECT_EQ(Exit("report " + run.string()), 0) << LastErr();  // its own report, where it belongs
  // A FIFO (or a device) is not replaced by a regular file.
  const fs::path fifo = dir_ / "fifo.html";
  ASSERT_EQ(mkfifo(fifo.c_str(), 0644), 0);
  EXPECT_EQ(Exit("report " + run.string() + " --output " + fifo.string()), 2);
  EXPECT_NE(LastErr().find("exists and is not a regular file (a device, FIFO or socket)"), std::string::npos)
      << LastErr();
  EXPECT_EQ(Exit("export " + run.string() + " --output " + fifo.string()), 2);
  struct stat st {};
  ASSERT_EQ(lstat(fifo.c_str(), &st), 0);
  EXPECT_TRUE(S_ISFIFO(st.st_mode));
  // An existing regular file outside is written; nothing else is left beside it.
  Write("old.csv", "old");
  ASSERT_EQ(Exit("export " + run.string() + " --output " + (dir_ / "old.csv").string()), 0) << LastErr();
  EXPECT_EQ(Slurp(dir_ / "old.csv"), Slurp(run / "evaluations.csv"));
}

TEST_F(ResultsFolders, AManifestCannotSendABatchResumeElsewhere) {
  const std::string small = Write("small.toml", study_text::CableAreaGrid("small", "e_mm = 100.0", 500.0, 1000));
  ASSERT_EQ(Exit("batch " + small + " --output-dir " + results().string()), 0) << LastErr();
  const fs::path batch = BatchFolder();
  json manifest = ReadJsonFile(batch / "batch.json");
  EXPECT_EQ(manifest["entries"][0]["results_dir"], "runs/small");
  manifest["entries"][0].erase("exit_code");
  for (const std::string& elsewhere : {(dir_ / "outside").string(), std::string("runs/../../outside")}) {
    manifest["entries"][0]["results_dir"] = elsewhere;
    std::ofstream(batch / "batch.json") << manifest.dump(2);
    EXPECT_EQ(Exit("batch --resume " + batch.string()), 2) << elsewhere;
    EXPECT_NE(LastErr().find("a batch keeps each study's results in runs/<study name> of its own folder"),
              std::string::npos)
        << LastErr();
    EXPECT_FALSE(fs::exists(dir_ / "outside"));
  }
}

TEST_F(ResultsFolders, AFolderIsCheckedBeforeItIsLocked) {
  fs::create_directories(dir_ / "plain");
  EXPECT_EQ(Exit("batch --resume " + (dir_ / "plain").string()), 2);
  EXPECT_NE(LastErr().find("not a batch folder (no batch.json)"), std::string::npos) << LastErr();
  EXPECT_EQ(Exit("batch --resume " + (dir_ / "nonexistent").string()), 2);
  EXPECT_NE(LastErr().find("no such batch folder to resume"), std::string::npos) << LastErr();
  const fs::path run = PointsRun();
  fs::remove(run / "record.sqlite");
  fs::remove(run / FolderLock::kFileName);
  EXPECT_EQ(Exit("run --resume " + run.string()), 2);
  EXPECT_NE(LastErr().find("record.sqlite does not exist: not a results folder of a run that can be resumed"),
            std::string::npos)
      << LastErr();
  EXPECT_FALSE(fs::exists(dir_ / "plain" / FolderLock::kFileName));
  EXPECT_FALSE(fs::exists(run / FolderLock::kFileName));
  // A study may not take the batch folders' name.
  EXPECT_EQ(Exit("check " + Write("b.toml", study_text::CableAreaGrid("batch", "e_mm = 100.0", 500.0, 1000))), 2);
  EXPECT_NE(LastErr().find("[study] name 'batch' is taken"), std::string::npos) << LastErr();
}

TEST_F(ResultsFolders, TheLockNamesItsOwnerOrSaysItIsStarting) {
  {
    const FolderLock mine(dir_);
    try {
      const FolderLock again(dir_);  // another open file: refused like another process
      FAIL() << "locked twice";
    } catch (const RecordError& e) {
      EXPECT_NE(std::string(e.what()).find("(PID " + std::to_string(getpid()) + ")"), std::string::npos) << e.what();
    }
  }
  // An owner that has locked but not yet written its PID.
  const int fd = open((dir_ / FolderLock::kFileName).c_str(), O_RDWR | O_TRUNC);
  ASSERT_GE(fd, 0);
  ASSERT_EQ(flock(fd, LOCK_EX), 0);
  try {
    const FolderLock again(dir_);
    FAIL() << "locked twice";
  } catch (const RecordError& e) {
    EXPECT_NE(std::string(e.what()).find("in use by another rehabopt process (one that is just starting)"),
              std::string::npos)
        << e.what();
  }
  close(fd);
}

TEST_F(ResultsFolders, ARecordIsReadOnlyAsARegularFileAndReadOnlyFoldersAreRead) {
  const fs::path run = PointsRun();
  const std::string csv = Slurp(run / "evaluations.csv");
  // A FIFO in the record's place is refused at once (SQLite would wait on it forever).
  fs::create_directories(dir_ / "fifo");
  ASSERT_EQ(mkfifo((dir_ / "fifo" / "record.sqlite").c_str(), 0644), 0);
  launcher_ = {"timeout", "20"};
  EXPECT_EQ(Exit("export " + (dir_ / "fifo").string()), 2);
  EXPECT_NE(LastErr().find("not a regular file, so not a record"), std::string::npos) << LastErr();
  EXPECT_EQ(Exit("report " + (dir_ / "fifo").string() + " --output " + (dir_ / "r.html").string()), 2);
  // A folder nothing can be created in (an immutable folder stands for a read-only mount):
  // the finished record is read as immutable.
  if (std::system(("chattr +i " + run.string() + " 2>/dev/null").c_str()) != 0) {
    GTEST_SKIP() << "chattr +i is not supported here";
  }
  const int exported = Exit("export " + run.string() + " --output " + (dir_ / "copy.csv").string());
  const int reported = Exit("report " + run.string() + " --output " + (dir_ / "copy.html").string());
  std::system(("chattr -i " + run.string()).c_str());
  EXPECT_EQ(exported, 0) << LastErr();
  EXPECT_EQ(reported, 0) << LastErr();
  EXPECT_EQ(Slurp(dir_ / "copy.csv"), csv);
}

// A record of 2^18 history rows (an export of which, built in memory, took 4 GB per million
// rows) exported as JSON: the exporting process's peak memory stays bounded.
TEST_F(ResultsFolders, ExportStreamsALargeRecordInBoundedMemory) {
  const fs::path run = PointsRun();
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open((run / "record.sqlite").c_str(), &db), SQLITE_OK);
  for (int k = 0; k < 16; ++k) {  // 4 rows, doubled 16 times
    ASSERT_EQ(sqlite3_exec(db,
                           "CREATE TEMP TABLE t AS SELECT * FROM history; UPDATE t SET \"index\" = \"index\" + "
                           "(SELECT count(*) FROM history); INSERT INTO history SELECT * FROM t; DROP TABLE t;",
                           nullptr, nullptr, nullptr),
              SQLITE_OK)
        << sqlite3_errmsg(db);
  }
  sqlite3_close(db);
  constexpr int kRows = 4 << 16;
  ASSERT_EQ(rehabopt_test::CountRows(run, "history"), kRows);
  // Under ASan the child keeps at most 16 MB of freed memory in quarantine (256 MB by
  // default), so that its peak is the program's, not the sanitizer's.
  const char* asan = std::getenv("ASAN_OPTIONS");
  const std::string saved = asan ? asan : "";
  if (kAddressSanitizer) setenv("ASAN_OPTIONS", (saved + (saved.empty() ? "" : ":") + "quarantine_size_mb=16").c_str(), 1);
  const pid_t pid = Spawn({"export", run.string(), "--format", "json"});  // stdout to /dev/null
  if (kAddressSanitizer) asan ? setenv("ASAN_OPTIONS", saved.c_str(), 1) : unsetenv("ASAN_OPTIONS");
  int status = 0;
  rusage usage{};
  ASSERT_EQ(wait4(pid, &status, 0, &usage), pid);
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << LastErr();
  // The JSON is about 200 MB; streamed, the process holds a chunk of it beside what any run
  // of the program holds (50 MB in Release, 85 MB under ASan: its libraries, TBB, pagmo).
  constexpr long kBoundKiB = (kAddressSanitizer ? 240 : 160) * 1024;
  EXPECT_LT(usage.ru_maxrss, kBoundKiB) << "peak RSS in KiB";
  ASSERT_EQ(Exit("export " + run.string() + " --format json --output " + (dir_ / "all.json").string()), 0);
  std::ifstream all(dir_ / "all.json");
  std::string line, last;
  int rows = 0;
  for (; std::getline(all, line); last = line) rows += line.starts_with("    \"index\": ") ? 1 : 0;
  EXPECT_EQ(rows, kRows);
  EXPECT_EQ(last, "]");
}

TEST_F(ResultsFolders, AnEmptyFileNameIsAStudyError) {
  std::string text = OnPoints();
  text.replace(text.find("\"points.csv\""), 12, "\"\"");
  EXPECT_EQ(Exit("check " + Write("empty.toml", text)), 2);
  EXPECT_NE(LastErr().find("empty.toml:24:15: points_file must name a file (relative to the study file), got \"\""),
            std::string::npos)
      << LastErr();
}

}  // namespace
}  // namespace rehabopt
