#pragma once
// Many studies at once: every study file (and every point of its [sweep]) runs as its own
// `rehabopt run` process with its own results folder and record, `jobs` at a time with
// `threads` worker threads each, so that jobs x threads says how the cores are shared.
// Processes rather than threads: a study's back-ends (Ipopt's MUMPS) and its Ctrl-C
// handling stay those of a single run, and one study crashing cannot take the others down.
//
// The batch folder (<output-dir>/batch/<time stamp>/) holds batch.json (the manifest: each
// entry's study, results folder and exit code, rewritten as entries finish), runs/ (each
// entry's results folder, runs/<study>/), batch.md (the table comparing the optima) and
// logs/ (each run's stdout and stderr). A batch stopped by Ctrl-C or killed continues with
// `rehabopt batch --resume <batch folder>`, which trusts no path of the manifest: every
// folder it writes is the batch folder's own.
#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "engine/mpi_ranks.hpp"
#include "engine/run_summary.hpp"

namespace rehabopt {

// What batch.json keeps of a finished entry's summary: the comparison's columns.
struct BatchResult {
  SummaryGoal objective;
  std::map<std::string, SweptValue> sweep;
  std::int64_t evaluations = 0;        // of all its runs
  std::optional<SummaryPoint> best;    // the best feasible point, not the reference
  std::optional<SummaryPoint> reference;
  bool operator==(const BatchResult&) const = default;
};

struct BatchEntry {
  std::string file;      // the study file, absolute
  int sweep_point = -1;  // its [sweep] point, or -1
  std::string name;
  std::string results_dir;         // relative to the batch folder: runs/<name> (EntryFolder)
  // The study file's fingerprint and those of the files it reads (path -> fingerprint),
  // as the batch read them: a resume refuses to run an entry whose inputs changed.
  std::map<std::string, std::string> inputs;
  std::optional<int> exit_code;    // none: not run yet; negative: killed by that signal
  std::optional<double> wall_time_s;
  std::optional<std::string> host;  // where it ran (under mpirun: with its rank)
  std::optional<int> rank;
  std::optional<BatchResult> result;  // once it wrote its summary
  // Ended with an outcome (not a stop or a crash): a resume does not rerun it.
  bool Finished() const;
  bool operator==(const BatchEntry&) const = default;
};

// batch.json.
struct BatchManifest {
  std::string created_utc;
  std::vector<BatchEntry> entries;
  int jobs = 0, threads_per_study = 0, cores = 0;  // jobs and cores per rank under mpirun
  int ranks = 1;
  std::optional<std::uint64_t> seed;  // --seed: every entry runs with it, also after a resume
  bool operator==(const BatchManifest&) const = default;
};
// The folder a batch's runs go in, and an entry's results folder in its batch folder.
inline constexpr const char* kBatchRunsFolder = "runs";
std::filesystem::path EntryFolder(const std::filesystem::path& batch_dir, const BatchEntry& e);
nlohmann::json ToJson(const BatchManifest& m);
// Throws RecordError naming `where` and the key that is missing or wrong.
BatchManifest BatchManifestFromJson(const nlohmann::json& j, const std::string& where);

struct BatchOptions {
  std::vector<std::filesystem::path> studies;  // study files; each may sweep
  std::filesystem::path output_dir = "results";
  std::filesystem::path resume;  // a batch folder to continue instead
  int jobs = 0;     // studies at once; 0: min(studies, cores)
  int jobs_per_rank = 0;  // under mpirun: studies at once per rank; 0: one
  int threads = 0;  // worker threads per study; 0: cores / jobs (at least 1), per host under mpirun
  std::optional<std::uint64_t> seed;
  std::filesystem::path executable;  // the rehabopt binary that runs each study
};

struct BatchOutcome {
  std::filesystem::path dir;
  BatchManifest manifest;
  int exit_code = 0;
};

// Throws StudyError before starting anything when a study file is bad. Under mpirun, rank 0
// runs this with `ranks` (it coordinates and runs its own share) and every other rank
// RunBatchRank.
BatchOutcome RunBatch(const BatchOptions& options, MpiRanks* ranks = nullptr);
void RunBatchRank(const BatchOptions& options, MpiRanks& ranks);

// The comparison of the entries' optima, as a terminal table or Markdown.
std::string BatchTable(const BatchManifest& manifest, bool markdown);

}  // namespace rehabopt
