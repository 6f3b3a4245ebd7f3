#pragma once
// The durable record of a run: record.sqlite in its results folder (WAL journal, one
// transaction per row), written as evaluations finish so that a run killed at any moment
// keeps every evaluation that had finished.
//
//  - `evaluations`: every evaluation the study computed (any thread, as it finished): the
//    design, the values, status and message, wall time, Monte-Carlo seed and sample count,
//    and the key of the evaluator settings it was computed with. It is also the cache that
//    `--resume` serves finished evaluations from.
//  - `history`: each solver run's sequence of evaluations, as the back-end saw them (served
//    ones included), in study units; `rehabopt export` writes it as a table. It is derived
//    (a resumed run replays it from the start), so it is written in batches, at most 0.2 s
//    or 512 rows behind, and in full by Flush.
#include <sqlite3.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <mutex>
#include <span>
#include <string>
#include <unordered_map>
#include <vector>

#include <nlohmann/json.hpp>

#include "engine/files.hpp"
#include "engine/study.hpp"
#include "solvers/solver.hpp"

namespace rehabopt {

class StudyProblem;

// Every value a design's evaluation depends on besides the design: problem kind and fixed
// parameters, evaluators with their settings, and which metrics are objective, constraints,
// residuals and record columns. Evaluations with equal keys and equal designs are equal.
std::string EvaluationSettingsKey(const Study& study);

class EvaluationRecord {
 public:
  // Creates dir/record.sqlite, or with `resume` opens the one there and loads its finished
  // evaluations as the cache (those made under other settings stay in the file, unused).
  EvaluationRecord(const std::filesystem::path& dir, const Study& study, bool resume);
  ~EvaluationRecord();
  EvaluationRecord(const EvaluationRecord&) = delete;
  EvaluationRecord& operator=(const EvaluationRecord&) = delete;

  static constexpr const char* kFileName = "record.sqlite";

  // The cache: a finished, successful evaluation of x under this study's settings.
  bool Find(std::span<const double> x, PointValue& value) const;
  // Records one computed evaluation (thread-safe).
  void Store(const StudyProblem& problem, std::span<const double> x, const PointValue& value, double wall_seconds);

  // The solver run that following evaluations belong to (0-based [[solver]] index).
  void BeginRun(int run) { run_.store(run); }
  // One entry of a run's history (thread-safe), in the study's units.
  void Append(int run, const std::string& backend, const Evaluation& e, const StudyProblem& problem);
  // Writes the history entries not yet written (the destructor does too).
  void Flush();

  int served() const { return served_.load(); }
  int computed() const { return computed_.load(); }
  int cached() const { return static_cast<int>(cache_.size()); }

 private:
  void Exec(const std::string& sql);

  const Study& study_;
  std::string key_;
  std::int64_t mc_seed_ = -1, mc_samples_ = -1;  // -1: the study has no Monte-Carlo evaluator
  int num_values_ = 0;  // design, objective and metric columns of both tables
  sqlite3* db_ = nullptr;
  sqlite3_stmt* insert_evaluation_ = nullptr;
  sqlite3_stmt* insert_history_ = nullptr;
  struct PendingEntry {
    int run;
    std::string backend;
    Evaluation evaluation;
    const StudyProblem* problem;
  };
  void FlushLocked();
  std::vector<PendingEntry> pending_;
  std::chrono::steady_clock::time_point last_flush_ = std::chrono::steady_clock::now();
  mutable std::mutex mutex_;
  std::unordered_map<std::string, PointValue> cache_;  // key: the bytes of x
  std::atomic<int> run_{0};
  mutable std::atomic<int> served_{0};
  std::atomic<int> computed_{0};
};

// The record of a results folder as a table: its `history` (what every solver run
// evaluated, in order) or its `evaluations` (what was computed, in the order it finished).
struct RecordTable {
  std::vector<std::string> columns;
  std::vector<std::vector<nlohmann::json>> rows;  // numbers, strings or null
};
RecordTable ReadRecord(const std::filesystem::path& results_dir, const std::string& table = "history");
std::string RecordCsv(const RecordTable& t);
nlohmann::json RecordJson(const RecordTable& t);  // an array of objects, one per row

}  // namespace rehabopt
