#pragma once
// Runs a loaded study: every [[solver]] in turn on the same problem, the reference design
// evaluated, the record streamed to evaluations.csv, then summary.json / summary.md.
#include <cstdint>
#include <filesystem>
#include <optional>

#include <nlohmann/json.hpp>

#include "engine/study.hpp"

namespace rehabopt {

// Fixed exit codes of `rehabopt` (README, "Exit codes").
enum ExitCode : int {
  kExitOk = 0,
  kExitInternal = 1,
  kExitBadInput = 2,        // bad command line or study file
  kExitUnavailable = 3,     // a requested back-end is not built in
  kExitSolverFailed = 4,    // a run ended with a solver or evaluation failure
  kExitNoFeasible = 5,      // the runs finished but none found a feasible design
};

struct RunOptions {
  std::filesystem::path output_dir = "results";
  std::optional<std::uint64_t> seed;  // overrides [study] seed
  int threads = 0;                    // 0: all cores
};

struct StudyOutcome {
  std::filesystem::path results_dir;
  nlohmann::json summary;
  int exit_code = kExitOk;
};

StudyOutcome RunStudy(Study study, const RunOptions& options);

// The summary as a terminal table and as Markdown, both rendered from summary.json.
std::string SummaryText(const nlohmann::json& summary);
std::string SummaryMarkdown(const nlohmann::json& summary);

}  // namespace rehabopt
