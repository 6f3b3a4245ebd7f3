#pragma once
// A fixture for tests that run the rehabopt executable: a fresh temporary folder per test,
// and the command's exit code, stdout and stderr.
#include <gtest/gtest.h>

#include <sqlite3.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "engine/record.hpp"

namespace rehabopt_test {
namespace fs = std::filesystem;

inline std::string Slurp(const fs::path& p) {
  std::ifstream in(p);
  return {std::istreambuf_iterator<char>(in), {}};
}

// Rows of a table of the record in a results folder (-1 while there is none), read as
// another process would while a run writes it.
inline int CountRows(const fs::path& results, const char* table) {
  sqlite3* db = nullptr;
  int n = -1;
  const fs::path file = results / "record.sqlite";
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

// Waits (at most 60 s) until a running study has recorded `rows` evaluations.
inline void WaitForRows(const fs::path& results, int rows) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (CountRows(results, "evaluations") < rows && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
}

// Holds the write lock of a results folder's record (BEGIN IMMEDIATE) for its lifetime, as
// another process writing to it would.
class RecordWriteLock {
 public:
  explicit RecordWriteLock(const fs::path& results) {
    EXPECT_EQ(sqlite3_open_v2((results / "record.sqlite").c_str(), &db_, SQLITE_OPEN_READWRITE, nullptr), SQLITE_OK);
    sqlite3_busy_timeout(db_, 5000);  // while the run writes
    EXPECT_EQ(sqlite3_exec(db_, "BEGIN IMMEDIATE", nullptr, nullptr, nullptr), SQLITE_OK) << sqlite3_errmsg(db_);
  }
  ~RecordWriteLock() {
    sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
    sqlite3_close(db_);
  }
  RecordWriteLock(const RecordWriteLock&) = delete;
  RecordWriteLock& operator=(const RecordWriteLock&) = delete;

 private:
  sqlite3* db_ = nullptr;
};

// Waits (at most `seconds`) until `file` holds `text` `times` times; whether it did.
inline bool WaitForText(const fs::path& file, const std::string& text, int times, int seconds) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(seconds);
  auto count = [&] {
    const std::string all = Slurp(file);
    int n = 0;
    for (auto at = all.find(text); at != std::string::npos; at = all.find(text, at + 1)) ++n;
    return n;
  };
  while (count() < times && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return count() >= times;
}

// A table of the record without what legitimately differs between runs: wall times, row ids.
inline nlohmann::json ComparableRecord(const fs::path& results, const std::string& table) {
  nlohmann::json rows = rehabopt::RecordJson(rehabopt::ReadRecord(results, table));
  for (nlohmann::json& r : rows) {
    r.erase("wall_time_s");
    r.erase("id");
  }
  return rows;
}

// A batch entry's results folder: batch.json's results_dir is relative to the batch folder.
inline fs::path EntryDir(const fs::path& batch, const nlohmann::json& entry) {
  return batch / entry["results_dir"].get<std::string>();
}

// Each run's best point of a summary: back-end, design and objective.
inline nlohmann::json Optima(const nlohmann::json& summary) {
  nlohmann::json out = nlohmann::json::array();
  for (const auto& r : summary["runs"]) out.push_back({r["backend"], r["best"]["design"], r["best"]["objective"]});
  return out;
}

struct Result {
  int exit_code;
  std::string out;  // stdout
  std::string err;  // stderr
};

class CliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("rehabopt_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  // `rehabopt ARGS` through the shell, to its end.
  Result Run(const std::string& args) {
    std::string cmd;
    for (const std::string& word : launcher_) cmd += word + " ";
    cmd += std::string(REHABOPT_CLI) + " " + args + " >" + (dir_ / "out").string() + " 2>" +
                            (dir_ / "err").string();
    const int status = std::system(cmd.c_str());
    return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, Slurp(dir_ / "out"), Slurp(dir_ / "err")};
  }
  int Exit(const std::string& args) { return Run(args).exit_code; }
  std::string LastOut() const { return Slurp(dir_ / "out"); }
  std::string LastErr() const { return Slurp(dir_ / "err"); }
  // The batch folder that the last `batch` named on stderr.
  fs::path BatchFolder() const {
    const std::string err = LastErr();
    const auto at = err.find("batch folder: ");
    if (at == std::string::npos) return {};
    return err.substr(at + 14, err.find('\n', at) - at - 14);
  }

  // `rehabopt ARGS...` started in the background (stdout dropped, stderr to LastErr()).
  pid_t Spawn(std::vector<std::string> args) {
    const pid_t pid = fork();
    if (pid == 0) {
      const std::string err = (dir_ / "err").string();
      if (!freopen("/dev/null", "w", stdout) || !freopen(err.c_str(), "w", stderr)) _exit(126);
      args.insert(args.begin(), REHABOPT_CLI);
      args.insert(args.begin(), launcher_.begin(), launcher_.end());
      std::vector<char*> argv;
      for (auto& a : args) argv.push_back(a.data());
      argv.push_back(nullptr);
      execv(args[0].c_str(), argv.data());
      _exit(127);
    }
    return pid;
  }

  std::string Study(const std::string& name) const { return std::string(REHABOPT_SOURCE_DIR) + "/studies/" + name; }
  std::string Write(const std::string& name, const std::string& text) {
    std::ofstream(dir_ / name) << text;
    return (dir_ / name).string();
  }
  fs::path results() const { return dir_ / "results"; }

  fs::path dir_;
  std::vector<std::string> launcher_;  // words before the executable (mpirun and its options)
};

}  // namespace rehabopt_test
