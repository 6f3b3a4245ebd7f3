#pragma once
// Runs a loaded study: every [[solver]] in turn on the same problem, every evaluation into
// the durable record (record.sqlite, engine/record.hpp) as it finishes, the reference design
// evaluated, then summary.json, summary.md and evaluations.csv (the record's history).
#include <cstdint>
#include <filesystem>
#include <optional>

#include <nlohmann/json.hpp>

#include "engine/progress.hpp"
#include "engine/run_summary.hpp"
#include "engine/study.hpp"

namespace rehabopt {

class EvaluationRanks;
class MpiRanks;

// Fixed exit codes of `rehabopt` (README, "Exit codes").
enum ExitCode : int {
  kExitOk = 0,
  kExitInternal = 1,
  kExitBadInput = 2,        // bad command line or study file
  kExitUnavailable = 3,     // a requested back-end is not built in
  kExitSolverFailed = 4,    // a run ended with a solver or evaluation failure
  kExitNoFeasible = 5,      // the runs finished but none found a feasible design
  kExitInterrupted = 130,   // stopped by Ctrl-C (128 + SIGINT); resume with --resume
};
// How a stopped run or batch ends: 128 + the signal that stopped it (130 for Ctrl-C, 143 for
// SIGTERM, 129 for SIGHUP; 130 when no signal did, e.g. another MPI rank's stop).
int InterruptedExitCode();
bool IsInterruptedExit(int code);

// This machine's hardware threads (at least 1): what `--threads` and `--jobs` default from.
int HardwareCores();

// The most worker threads a run (or a batch's jobs x threads) may ask for.
inline constexpr int kMaxThreads = 256;

struct RunOptions {
  std::filesystem::path output_dir = "results";  // receives <study>/<run-id>/
  // The exact results folder instead (new or empty), or with `resume` the folder of the
  // interrupted run to continue.
  std::filesystem::path results_dir;
  bool resume = false;
  Progress::Mode progress = Progress::Mode::kOff;
  std::optional<std::uint64_t> seed;  // overrides [study] seed
  int threads = 0;                    // 0: all cores
  // Under mpirun: the other ranks that compute the sampling back-ends' points.
  EvaluationRanks* ranks = nullptr;
};

struct StudyOutcome {
  std::filesystem::path results_dir;
  RunSummary summary;  // as summary.json has it
  int exit_code = kExitOk;
};

StudyOutcome RunStudy(Study study, const RunOptions& options);

// Rank > 0 of `mpirun -n N rehabopt run STUDY`: computes the points rank 0 hands out, on
// the study rank 0 announces (its study.resolved.toml), until rank 0's run ends.
void ServeStudyEvaluations(MpiRanks& ranks, int threads);

// The summary as a terminal table and as Markdown.
std::string SummaryText(const RunSummary& summary);
std::string SummaryMarkdown(const RunSummary& summary);
// A value as a table cell: 6 significant digits, yes/no, "-" for none (NaN, null).
std::string CellText(double v);
std::string CellText(const std::optional<double>& v);
std::string CellText(const nlohmann::json& v);  // a record's cell, a swept value
std::string CellText(bool) = delete;  // YesNo
std::string YesNo(bool b);
std::string CellText(const SweptValue& v);
// Rows of cells as an aligned text table or a Markdown table; the first row is the header.
// A text table wider than kTextTableWidth columns is printed in parts that fit.
inline constexpr std::size_t kTextTableWidth = 120;
std::string RenderTable(const std::vector<std::vector<std::string>>& rows, bool markdown);

}  // namespace rehabopt
