#pragma once
// The durable record of a run: record.sqlite in its results folder (WAL journal, one
// transaction per row), written as evaluations finish so that a run killed at any moment
// keeps every evaluation that had finished.
//
//  - `evaluations`: every evaluation the study computed (any thread, as it finished): the
//    design, the values, status and message, wall time, Monte-Carlo seed and sample count,
//    the key of the evaluator settings it was computed with, and for gradient evaluations
//    the outputs' Jacobian. It is also what `--resume` serves finished evaluations from.
//  - `meta`: the schema version and the run's study.resolved.toml as it was written, so a
//    resume refuses a damaged record or an edited resolved study.
//  - `history`: each solver run's sequence of evaluations, as the back-end saw them (served
//    ones included), in study units; `rehabopt export` writes it as a table. It is derived
//    (a resumed run replays it from the start), so it is written in batches, at most 0.2 s
//    or 512 rows behind, and in full by Flush.
#include <sqlite3.h>

#include <atomic>
#include <chrono>
#include <deque>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <mutex>
#include <span>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "engine/evaluation_store.hpp"
#include "engine/files.hpp"
#include "engine/study.hpp"
#include "solvers/solver.hpp"

namespace rehabopt {

// Every value a design's evaluation depends on besides the design: problem kind and fixed
// parameters, evaluators with their settings, and which metrics are objective, constraints,
// residuals and record columns. Evaluations with equal keys and equal designs are equal.
std::string EvaluationSettingsKey(const Study& study);

class EvaluationRecord final : public EvaluationStore {
 public:
  // Creates dir/record.sqlite for a new run, keeping `resolved_text` (the run's
  // study.resolved.toml) in it; or with `resume` opens the one there, checks that it is a
  // record of this version whose study is `resolved_text`, and loads its evaluations to be
  // served again (those made under other settings stay in the file, unused). A damaged or
  // foreign record, or a changed resolved study, is a RecordError; a record that cannot be
  // written is a WriteError naming the file and the operating system's reason.
  EvaluationRecord(const std::filesystem::path& dir, const Study& study, const std::string& resolved_text, bool resume);
  ~EvaluationRecord();
  EvaluationRecord(const EvaluationRecord&) = delete;
  EvaluationRecord& operator=(const EvaluationRecord&) = delete;

  static constexpr const char* kFileName = "record.sqlite";
  static constexpr int kSchemaVersion = 2;

  // The value of x, if the run has it: computed before in this run (successful values only,
  // as an optimiser asking twice gets it), or the next evaluation of x that an earlier
  // session of this run recorded (successes and failures, in the order they were made), so
  // that a resumed run repeats the uninterrupted run's requests row for row.
  bool Find(std::span<const double> x, PointValue& value) const override;
  // Whether Find(x) would serve x, without serving it.
  bool Has(std::span<const double> x) const override;
  // The same for an evaluation with the outputs' Jacobian (num_outputs x design variables).
  bool FindWithJacobian(std::span<const double> x, PointValue& value, Eigen::MatrixXd& jacobian) const override;
  // Records one computed evaluation (thread-safe), with its Jacobian when it has one.
  void Store(const StudyProblem& problem, std::span<const double> x, const PointValue& value, double wall_seconds,
             const Eigen::MatrixXd* jacobian = nullptr) override;

  // The solver run that following evaluations belong to (0-based [[solver]] index).
  void BeginRun(int run) { run_.store(run); }
  // One entry of a run's history (thread-safe), in the study's units.
  void Append(int run, const std::string& backend, const Evaluation& e, const StudyProblem& problem);
  // Writes the history entries not yet written (the destructor does too).
  void Flush();

  int served() const { return served_.load(); }
  int computed() const { return computed_.load(); }
  // Evaluations of earlier sessions not yet served again.
  int cached() const;

 private:
  void Exec(const std::string& sql);
  // SQLite's and the operating system's reason for the last error; `errno_after`: errno
  // right after the failed call.
  std::string Reason(int errno_after) const;
  [[noreturn]] void Fail(const std::string& what, int errno_after) const;  // a WriteError with that reason
  void CheckResumable(const std::string& resolved_text);
  void LoadPrevious();
  // An earlier session's row for x of the asked kind, next in line; moved into `value`.
  struct Previous {
    bool gradient;
    PointValue value;
    std::vector<double> jacobian;  // column-major, gradient rows that succeeded
  };
  bool TakePrevious(std::span<const double> x, bool gradient, Previous& out) const;

  const Study& study_;
  std::filesystem::path file_;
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
    std::vector<double> columns;  // the value columns in study units, NaN for none
  };
  void FlushLocked();
  std::vector<PendingEntry> pending_;
  std::chrono::steady_clock::time_point last_flush_ = std::chrono::steady_clock::now();
  mutable std::mutex mutex_;
  // key: the bytes of x
  mutable std::unordered_map<std::string, PointValue> values_;              // this session's successes
  mutable std::unordered_map<std::string, std::deque<Previous>> previous_;  // earlier sessions' rows, in order
  std::atomic<int> run_{0};
  mutable std::atomic<int> served_{0};
  std::atomic<int> computed_{0};
};

// The record of a results folder (engine/record_table.cpp), opened read-only: a regular file
// only, and a finished record on a read-only mount as immutable. As a table: its `history` (what every solver run
// evaluated, in order) or its `evaluations` (what was computed, in the order it finished).
// With `max_rows` (> 0) a larger table is read thinned: every stride-th row, in order.
struct RecordTable {
  std::vector<std::string> columns;
  std::vector<std::vector<nlohmann::json>> rows;  // numbers, strings or null
  std::int64_t total_rows = 0;                    // in the table
  std::int64_t stride = 1;                        // 1: every row
};
RecordTable ReadRecord(const std::filesystem::path& results_dir, const std::string& table = "history",
                       std::int64_t max_rows = 0);
// The most history rows a run writes to evaluations.csv; above it, `rehabopt export` writes
// the table on demand (a big run's shutdown stays short).
inline constexpr std::int64_t kMaxCsvRows = 100000;
// The number of rows of a results folder's history.
std::int64_t HistoryRows(const std::filesystem::path& results_dir);
nlohmann::json RecordJson(const RecordTable& t);  // an array of objects, one per row
// A table of the record written row by row, in bounded memory, as CSV (a header line, then
// the cells in their shortest exact form) or JSON (an array of objects, one per row), in
// chunks handed to `sink`; or into a file, written whole or not at all (AtomicFile).
enum class RecordFormat { kCsv, kJson };
void StreamRecord(const std::filesystem::path& results_dir, const std::string& table, RecordFormat format,
                  const std::function<void(std::string_view)>& sink);
void WriteRecordFile(const std::filesystem::path& results_dir, const std::string& table, RecordFormat format,
                     const std::filesystem::path& output);

}  // namespace rehabopt
