#include "engine/batch.hpp"

#include <signal.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <map>
#include <optional>
#include <set>

#include "engine/batch_slots.hpp"
#include "engine/csv_table.hpp"
#include "engine/files.hpp"
#include "engine/json_reader.hpp"
#include "engine/record.hpp"
#include "engine/report.hpp"
#include "engine/run.hpp"
#include "engine/study.hpp"
#include "solvers/solver.hpp"

namespace rehabopt {
namespace {
using nlohmann::json;
namespace fs = std::filesystem;

std::string Outcome(int code) {
  switch (code) {
    case kExitOk: return "ok";
    case kExitInternal: return "internal error";
    case kExitBadInput: return "bad input";
    case kExitUnavailable: return "back-end unavailable";
    case kExitSolverFailed: return "solver or evaluation failed";
    case kExitNoFeasible: return "no feasible design";
    case 128 + SIGINT: return "interrupted";
    case 128 + SIGTERM: return "stopped by SIGTERM";
    case 128 + SIGHUP: return "stopped by SIGHUP";
    default: return code < 0 ? "killed by signal " + std::to_string(-code) + " (resumable)" : "exit code " + std::to_string(code);
  }
}

void Summarise(const fs::path& batch_dir, BatchEntry& entry) {
  const fs::path file = EntryFolder(batch_dir, entry) / "summary.json";
  if (!fs::exists(file)) return;
  RunSummary s;
  try {
    s = ReadRunSummary(file);
  } catch (const RecordError& e) {  // the entry's own outcome stands; the table shows no result
    std::cerr << "batch: " << entry.name << ": " << e.what() << '\n';
    return;
  }
  BatchResult& r = entry.result.emplace();
  r.objective = s.objective;
  r.sweep = s.study.sweep;
  for (const SummaryRun& run : s.runs) r.evaluations += run.evaluations;
  if (const SummaryPoint* best = s.BestFeasible()) r.best = *best;
  if (const SummaryPoint* reference = s.Reference()) r.reference = *reference;
}

void Write(const fs::path& dir, const BatchManifest& m) { WriteAtomically(dir / "batch.json", ToJson(m).dump(2) + "\n"); }

// SIGINT, SIGTERM, SIGHUP: stop starting studies, pass the stop on to the running ones.
extern "C" void OnBatchInterrupt(int signal) { RequestInterrupt(signal); }

// OnBatchInterrupt for as long as the batch runs.
class InterruptHandlers {
 public:
  InterruptHandlers() {
    struct sigaction sa {};
    sa.sa_handler = OnBatchInterrupt;
    sigemptyset(&sa.sa_mask);
    for (int k = 0; k < 3; ++k) sigaction(kSignals[k], &sa, &old_[k]);
  }
  ~InterruptHandlers() {
    for (int k = 0; k < 3; ++k) sigaction(kSignals[k], &old_[k], nullptr);
  }
  InterruptHandlers(const InterruptHandlers&) = delete;
  InterruptHandlers& operator=(const InterruptHandlers&) = delete;

 private:
  static constexpr int kSignals[3] = {SIGINT, SIGTERM, SIGHUP};
  struct sigaction old_[3] {};
};

// Studies at once per process: a local batch fills the cores; under mpirun each rank
// runs one unless told otherwise (the ranks are the parallelism).
int JobsPerRank(const BatchOptions& o, int entries, int cores, bool under_mpi) {
  if (under_mpi) return o.jobs_per_rank > 0 ? o.jobs_per_rank : 1;
  return o.jobs > 0 ? o.jobs : std::max(1, std::min(entries, cores));
}

// Worker threads per study: the host's cores shared among its ranks' jobs.
int ThreadsPerStudy(const BatchOptions& o, int jobs, int cores, int ranks_on_host) {
  return o.threads > 0 ? o.threads : std::max(1, cores / (jobs * ranks_on_host));
}

// How the batch shares the machine (or each host of a cluster): jobs x threads, printed
// at the start so that an oversubscription is seen before it costs.
void DescribeShares(const std::vector<RankShare>& shares, bool under_mpi) {
  const auto threads = [](int t) { return std::to_string(t) + " thread" + (t == 1 ? "" : "s"); };
  if (!under_mpi) {
    const RankShare& s = shares.front();
    std::cerr << ", " << s.slots << " at a time x " << threads(s.threads) << " each = " << s.slots * s.threads
              << " of " << s.cores << " cores"
              << (s.slots * s.threads > s.cores ? " (oversubscribed: expect each study to run slower)" : "") << '\n';
    return;
  }
  std::cerr << " over " << shares.size() << " MPI ranks\n";
  std::map<std::string, std::vector<const RankShare*>> by_host;
  for (const RankShare& s : shares) by_host[s.host].push_back(&s);
  for (const auto& [host, on_host] : by_host) {
    int used = 0;
    for (const RankShare* s : on_host) used += s->slots * s->threads;
    const RankShare& first = *on_host.front();
    std::cerr << "  " << host << ": " << on_host.size() << " rank" << (on_host.size() == 1 ? "" : "s") << " x "
              << first.slots << " at a time x " << threads(first.threads) << " each = " << used << " of "
              << first.cores << " cores"
              << (used > first.cores ? " (oversubscribed: expect each study to run slower)" : "") << '\n';
  }
}

// A study file's fingerprint and those of the files its study reads.
std::map<std::string, std::string> InputsOf(const fs::path& file, const Study& study) {
  std::map<std::string, std::string> inputs;
  std::string why;
  if (const auto text = ReadBoundedFile(file, StudyLimits::kFileBytes, why)) {
    inputs[fs::absolute(file).lexically_normal().string()] = ContentFingerprint(*text);
  }
  for (const Study::InputFile& f : study.inputs) inputs[f.path] = f.fingerprint;
  return inputs;
}

// Before a resume runs anything: the inputs of every entry still to run are those the batch read.
void CheckInputsUnchanged(const BatchManifest& m, const fs::path& manifest_file) {
  for (const BatchEntry& e : m.entries) {
    if (e.Finished()) continue;
    for (const auto& [path, fingerprint] : e.inputs) {
      std::string why;
      const auto text = ReadBoundedFile(path, std::max<std::uintmax_t>(StudyLimits::kFileBytes,
                                                                       StudyLimits::kPointsFileBytes), why);
      if (!text || ContentFingerprint(*text) != fingerprint) {
        throw RecordError(path + (text ? " changed" : " is gone (" + why + ")") + " since the batch " +
                          manifest_file.parent_path().string() + " started, and study '" + e.name +
                          "' still has to run: restore the file, or start a new batch");
      }
    }
  }
}

}  // namespace

fs::path EntryFolder(const fs::path& batch_dir, const BatchEntry& e) { return batch_dir / e.results_dir; }

bool BatchEntry::Finished() const {
  return exit_code && (*exit_code == kExitOk || *exit_code == kExitSolverFailed || *exit_code == kExitNoFeasible);
}

json ToJson(const BatchManifest& m) {
  json entries = json::array();
  for (const BatchEntry& e : m.entries) {
    json ej{{"file", e.file}, {"sweep_point", e.sweep_point}, {"name", e.name}, {"results_dir", e.results_dir},
            {"inputs", e.inputs}};
    if (e.exit_code) ej["exit_code"] = *e.exit_code;
    if (e.wall_time_s) ej["wall_time_s"] = *e.wall_time_s;
    if (e.host) ej["host"] = *e.host;
    if (e.rank) ej["rank"] = *e.rank;
    if (const auto& r = e.result) {
      json rj{{"objective", ToJson(r->objective)}, {"evaluations", r->evaluations}};
      if (!r->sweep.empty()) rj["sweep"] = ToJson(r->sweep);
      if (r->best) rj["best"] = ToJson(*r->best);
      if (r->reference) rj["reference"] = ToJson(*r->reference);
      ej["result"] = rj;
    }
    entries.push_back(ej);
  }
  json out{{"created_utc", m.created_utc}, {"entries", entries}, {"jobs", m.jobs},
           {"threads_per_study", m.threads_per_study}, {"cores", m.cores}, {"ranks", m.ranks}};
  if (m.seed) out["seed"] = *m.seed;
  return out;
}

BatchManifest BatchManifestFromJson(const json& j, const std::string& where) {
  const JsonNode n(j, "", where);
  BatchManifest m;
  m.created_utc = n["created_utc"].Str();
  m.entries = n["entries"].Map([&where](const JsonNode& e) {
    BatchEntry out{e["file"].Str(), static_cast<int>(e["sweep_point"].Int()), e["name"].Str(), e["results_dir"].Str(),
                   {}, {}, {}, {}, {}, {}};
    // Only folders the batch itself makes: a manifest can point nowhere else.
    if (!IsFolderName(out.name) || out.results_dir != std::string(kBatchRunsFolder) + "/" + out.name) {
      throw RecordError(where + ": entry '" + out.name.substr(0, 80) + "' has results_dir '" +
                        out.results_dir.substr(0, 200) + "'; a batch keeps each study's results in " +
                        kBatchRunsFolder + "/<study name> of its own folder");
    }
    if (e.Has("inputs")) {
      for (const auto& [path, fingerprint] : e["inputs"].Entries()) out.inputs[path] = fingerprint.Str();
    }
    if (e.Has("exit_code")) out.exit_code = static_cast<int>(e["exit_code"].Int());
    if (e.Has("wall_time_s")) out.wall_time_s = e["wall_time_s"].Num();
    if (e.Has("host")) out.host = e["host"].Str();
    if (e.Has("rank")) out.rank = static_cast<int>(e["rank"].Int());
    if (e.Has("result")) {
      const JsonNode r = e["result"];
      BatchResult& br = out.result.emplace();
      br.objective = ReadSummaryGoal(r["objective"]);
      br.evaluations = r["evaluations"].Int();
      if (r.Has("sweep")) br.sweep = ReadSweep(r["sweep"]);
      if (r.Has("best")) br.best = ReadSummaryPoint(r["best"]);
      if (r.Has("reference")) br.reference = ReadSummaryPoint(r["reference"]);
    }
    return out;
  });
  if (n.Has("jobs")) m.jobs = static_cast<int>(n["jobs"].Int());
  if (n.Has("threads_per_study")) m.threads_per_study = static_cast<int>(n["threads_per_study"].Int());
  if (n.Has("cores")) m.cores = static_cast<int>(n["cores"].Int());
  if (n.Has("ranks")) m.ranks = static_cast<int>(n["ranks"].Int());
  if (n.Has("seed")) m.seed = static_cast<std::uint64_t>(n["seed"].Int());
  return m;
}

std::string BatchTable(const BatchManifest& manifest, bool markdown) {
  std::vector<std::string> design, swept;  // of any entry, in first-seen order
  std::set<std::string> seen;
  bool any_reference = false;
  for (const BatchEntry& e : manifest.entries) {
    if (!e.result) continue;
    for (const auto& [name, v] : e.result->sweep) {
      if (seen.insert("sweep:" + name).second) swept.push_back(name);
    }
    any_reference = any_reference || e.result->reference;
    if (!e.result->best) continue;
    for (const auto& [name, v] : e.result->best->design) {
      if (seen.insert(name).second) design.push_back(name);
    }
  }
  std::vector<std::vector<std::string>> rows{{"study"}};
  for (const auto& k : swept) rows[0].push_back("swept " + k);
  for (const char* c : {"outcome", "objective", "best"}) rows[0].push_back(c);
  if (any_reference) rows[0].push_back("reference");
  rows[0].push_back("found by");
  for (const auto& d : design) rows[0].push_back(d);
  rows[0].push_back("evaluations");
  rows[0].push_back("wall time (s)");
  for (const BatchEntry& e : manifest.entries) {
    const BatchResult* r = e.result ? &*e.result : nullptr;
    const SummaryPoint* best = r && r->best ? &*r->best : nullptr;
    std::vector<std::string> row{e.name};
    for (const auto& k : swept) {
      const auto it = r ? r->sweep.find(k) : std::map<std::string, SweptValue>::const_iterator();
      row.push_back(r && it != r->sweep.end() ? CellText(it->second) : "-");
    }
    row.push_back(e.exit_code ? Outcome(*e.exit_code) : "not run");
    row.push_back(r ? r->objective.sense() + " " + r->objective.metric : "-");
    row.push_back(best ? CellText(best->objective) : "-");
    if (any_reference) row.push_back(r && r->reference ? CellText(r->reference->objective) : "-");
    row.push_back(best ? best->label : "-");
    for (const auto& d : design) {
      const auto it = best ? best->design.find(d) : NamedValues::const_iterator();
      row.push_back(best && it != best->design.end() ? CellText(it->second) : "-");
    }
    row.push_back(r ? std::to_string(r->evaluations) : "-");
    row.push_back(e.wall_time_s ? CellText(*e.wall_time_s) : "-");
    rows.push_back(row);
  }
  return RenderTable(rows, markdown);
}

BatchOutcome RunBatch(const BatchOptions& o, MpiRanks* ranks) {
  BatchOutcome out;
  BatchManifest& m = out.manifest;
  const int cores = HardwareCores();
  const StopOtherRanks stop_other_ranks(ranks);
  std::optional<FolderLock> lock;  // one batch process per batch folder
  if (!o.resume.empty()) {
    out.dir = o.resume;
    const fs::path manifest = out.dir / "batch.json";
    // Checked before the folder is locked (a folder that is not a batch is left as it was),
    // and read again under the lock.
    if (!fs::is_regular_file(manifest)) {
      throw RecordError(out.dir.string() + (fs::is_directory(out.dir) ? ": not a batch folder (no batch.json)"
                                                                      : ": no such batch folder to resume"));
    }
    BatchManifestFromJson(ReadJsonFile(manifest), manifest.string());
    lock.emplace(out.dir);
    m = BatchManifestFromJson(ReadJsonFile(manifest), manifest.string());
    if (o.seed && o.seed != m.seed) {
      throw RecordError("--seed " + std::to_string(*o.seed) + " contradicts the batch being resumed, which runs " +
                        (m.seed ? "with --seed " + std::to_string(*m.seed) : std::string("with each study's own seed")) +
                        ": leave --seed out");
    }
    CheckInputsUnchanged(m, manifest);
  } else {
    if (o.studies.empty()) throw RecordError("batch: no study files");
    // Every file is checked before anything runs.
    std::vector<std::string> issues;
    std::vector<BatchEntry> entries;
    std::map<std::string, fs::path> folders;
    const std::string stamp = UtcNow("%Y%m%dT%H%M%SZ");
    for (const fs::path& file : o.studies) {
      try {
        const std::vector<Study> studies = LoadStudies(file);
        for (const auto& w : studies.front().warnings) std::cerr << "warning: " << w << '\n';
        for (std::size_t k = 0; k < studies.size(); ++k) {
          const std::string& name = studies[k].name;
          if (folders.count(name)) {
            issues.push_back(file.string() + ": study '" + name + "' is already in this batch (from " +
                             folders[name].string() + "); each study needs its own name");
            continue;
          }
          folders[name] = file;
          entries.push_back({fs::absolute(file).string(), studies.size() > 1 ? static_cast<int>(k) : -1, name,
                             std::string(kBatchRunsFolder) + "/" + name, InputsOf(file, studies[k]), {}, {}, {}, {},
                             {}});
        }
      } catch (const StudyError& e) {
        issues.insert(issues.end(), e.issues().begin(), e.issues().end());
      }
    }
    if (!issues.empty()) throw StudyError(issues);
    // Created exclusively, so that batches started together never share a folder.
    out.dir = CreateNewFolder(o.output_dir / kBatchFolder, stamp);
    lock.emplace(out.dir);
    CreateNewFolder(out.dir, "logs");
    CreateNewFolder(out.dir, kBatchRunsFolder);
    for (BatchEntry& e : entries) CreateNewFolder(out.dir / kBatchRunsFolder, e.name);
    m.created_utc = stamp;
    m.entries = std::move(entries);
    m.seed = o.seed;
  }
  std::vector<BatchEntry>& entries = m.entries;
  const int n = static_cast<int>(entries.size());
  const int ranks_on_host = ranks ? ranks->ranks_on_host() : 1;
  const int jobs = JobsPerRank(o, n, cores, ranks != nullptr);
  LocalSlots local({o.executable, ThreadsPerStudy(o, jobs, cores, ranks_on_host)}, jobs, 0, ranks ? ranks->host() : "");
  const InterruptHandlers handlers;
  BatchSlots slots(local, ranks);
  m.jobs = jobs;
  m.threads_per_study = local.settings().threads;
  m.cores = cores;
  m.ranks = ranks ? ranks->size() : 1;
  Write(out.dir, m);

  int to_run = 0;
  for (const BatchEntry& e : entries) to_run += e.Finished() ? 0 : 1;
  std::cerr << "batch " << out.dir.string() << ": " << n << " studies (" << n - to_run << " already finished)";
  DescribeShares(slots.shares(), ranks != nullptr);

  bool forwarded = false;
  int next = 0, done = n - to_run;
  for (;;) {
    while (!InterruptRequested() && slots.HasFree() && next < n) {
      const int k = next++;
      if (entries[k].Finished()) continue;
      const fs::path log = out.dir / "logs" / (std::to_string(k) + "-" + entries[k].name + ".log");
      slots.Start({k, entries[k].file, entries[k].sweep_point, fs::absolute(EntryFolder(out.dir, entries[k])).string(),
                   log.string(), m.seed});
    }
    if (slots.Idle()) break;
    if (InterruptRequested() && !forwarded) {
      slots.Interrupt();
      forwarded = true;
      std::cerr << "batch: stopping; the running studies record what they finished\n";
    }
    for (const EntryEnd& end : slots.Wait()) {
      BatchEntry& e = entries[end.k];
      e.exit_code = end.exit_code;
      e.wall_time_s = end.wall_time_s;
      if (ranks) {
        e.host = end.host;
        e.rank = end.rank;
      }
      Summarise(out.dir, e);
      Write(out.dir, m);
      std::cerr << "[" << ++done << "/" << n << "] " << e.name << ": " << Outcome(*e.exit_code) << " ("
                << CellText(*e.wall_time_s) << " s" << (ranks ? ", rank " + std::to_string(end.rank) : "") << ")\n";
    }
  }

  WriteAtomically(out.dir / "batch.md", "# Batch " + out.dir.filename().string() + "\n\n" + BatchTable(m, true));
  bool any_finished = false;
  for (const BatchEntry& e : entries) any_finished = any_finished || fs::exists(EntryFolder(out.dir, e) / "summary.json");
  if (any_finished) WriteReport({out.dir}, out.dir / "report.html", false);  // the studies side by side
  bool interrupted = false, internal = false, failed = false, infeasible = false, bad = false;
  for (const BatchEntry& e : entries) {
    const int code = e.exit_code.value_or(kExitInterrupted);
    interrupted = interrupted || IsInterruptedExit(code);
    internal = internal || code == kExitInternal || code < 0;  // killed by a signal: a failure, resumable
    bad = bad || code == kExitBadInput || code == kExitUnavailable;
    failed = failed || code == kExitSolverFailed;
    infeasible = infeasible || code == kExitNoFeasible;
  }
  out.exit_code = interrupted ? InterruptedExitCode()
                  : internal  ? kExitInternal
                  : bad       ? kExitBadInput
                  : failed    ? kExitSolverFailed
                  : infeasible ? kExitNoFeasible
                               : kExitOk;
  return out;
}

void RunBatchRank(const BatchOptions& o, MpiRanks& ranks) {
  const int cores = HardwareCores();
  const int jobs = JobsPerRank(o, 0, cores, true);
  LocalSlots local({o.executable, ThreadsPerStudy(o, jobs, cores, ranks.ranks_on_host())}, jobs, ranks.rank(),
                   ranks.host());
  const InterruptHandlers handlers;
  RunBatchWorker(ranks, local);
}

}  // namespace rehabopt
