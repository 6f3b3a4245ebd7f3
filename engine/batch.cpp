#include "engine/batch.hpp"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <map>
#include <optional>
#include <set>
#include <thread>

#include "engine/files.hpp"
#include "engine/json_reader.hpp"
#include "engine/record.hpp"
#include "engine/report.hpp"
#include "engine/run.hpp"
#include "engine/study.hpp"
#include "solvers/solver.hpp"

extern char** environ;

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
    case kExitInterrupted: return "interrupted";
    default: return code < 0 ? "killed by signal " + std::to_string(-code) + " (resumable)" : "exit code " + std::to_string(code);
  }
}

// Launches one entry's run; its stdout and stderr go to the log. Its own process group:
// a Ctrl-C at the terminal reaches the batch, which passes it on exactly once.
pid_t Launch(const BatchOptions& o, const BatchEntry& entry, int threads, const fs::path& log) {
  std::vector<std::string> args{o.executable.string(), "run"};
  const fs::path results = entry.results_dir;
  if (fs::exists(results / EvaluationRecord::kFileName)) {
    args.insert(args.end(), {"--resume", results.string()});
  } else {
    // Started but nothing recorded: start again in the same (emptied) folder.
    std::error_code ec;
    for (const auto& file : fs::directory_iterator(results, ec)) {
      if (file.path().filename() != FolderLock::kFileName) fs::remove_all(file.path(), ec);
    }
    args.insert(args.end(), {entry.file, "--results-dir", results.string()});
    if (entry.sweep_point >= 0) args.insert(args.end(), {"--sweep-point", std::to_string(entry.sweep_point)});
    if (o.seed) args.insert(args.end(), {"--seed", std::to_string(*o.seed)});
  }
  args.insert(args.end(), {"--threads", std::to_string(threads), "--progress", "lines", "--format", "json"});
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);

  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
  posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETPGROUP);
  posix_spawnattr_setpgroup(&attr, 0);
  pid_t pid = 0;
  const int rc = posix_spawn(&pid, argv[0], &actions, &attr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  posix_spawnattr_destroy(&attr);
  if (rc != 0) throw std::runtime_error("cannot start " + o.executable.string() + ": " + std::strerror(rc));
  return pid;
}

void Summarise(BatchEntry& entry) {
  const fs::path file = fs::path(entry.results_dir) / "summary.json";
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

// SIGINT/SIGTERM: stop starting studies, pass the stop on to the running ones.
extern "C" void OnBatchInterrupt(int) { RequestInterrupt(); }

}  // namespace

bool BatchEntry::Finished() const {
  return exit_code && (*exit_code == kExitOk || *exit_code == kExitSolverFailed || *exit_code == kExitNoFeasible);
}

json ToJson(const BatchManifest& m) {
  json entries = json::array();
  for (const BatchEntry& e : m.entries) {
    json ej{{"file", e.file}, {"sweep_point", e.sweep_point}, {"name", e.name}, {"results_dir", e.results_dir}};
    if (e.exit_code) ej["exit_code"] = *e.exit_code;
    if (e.wall_time_s) ej["wall_time_s"] = *e.wall_time_s;
    if (const auto& r = e.result) {
      json rj{{"objective", ToJson(r->objective)}, {"evaluations", r->evaluations}};
      if (!r->sweep.empty()) rj["sweep"] = ToJson(r->sweep);
      if (r->best) rj["best"] = ToJson(*r->best);
      if (r->reference) rj["reference"] = ToJson(*r->reference);
      ej["result"] = rj;
    }
    entries.push_back(ej);
  }
  return {{"created_utc", m.created_utc}, {"entries", entries}, {"jobs", m.jobs},
          {"threads_per_study", m.threads_per_study}, {"cores", m.cores}};
}

BatchManifest BatchManifestFromJson(const json& j, const std::string& where) {
  const JsonNode n(j, "", where);
  BatchManifest m;
  m.created_utc = n["created_utc"].Str();
  m.entries = n["entries"].Map([](const JsonNode& e) {
    BatchEntry out{e["file"].Str(), static_cast<int>(e["sweep_point"].Int()), e["name"].Str(), e["results_dir"].Str(),
                   {}, {}, {}};
    if (e.Has("exit_code")) out.exit_code = static_cast<int>(e["exit_code"].Int());
    if (e.Has("wall_time_s")) out.wall_time_s = e["wall_time_s"].Num();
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

BatchOutcome RunBatch(const BatchOptions& o) {
  BatchOutcome out;
  BatchManifest& m = out.manifest;
  const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  std::optional<FolderLock> lock;  // one batch process per batch folder
  if (!o.resume.empty()) {
    out.dir = o.resume;
    lock.emplace(out.dir);
    m = BatchManifestFromJson(ReadJsonFile(out.dir / "batch.json"), (out.dir / "batch.json").string());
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
          entries.push_back({fs::absolute(file).string(), studies.size() > 1 ? static_cast<int>(k) : -1, name, "",
                             {}, {}, {}});
        }
      } catch (const StudyError& e) {
        issues.insert(issues.end(), e.issues().begin(), e.issues().end());
      }
    }
    if (!issues.empty()) throw StudyError(issues);
    // Created exclusively, so that batches started together never share a folder.
    out.dir = CreateNewFolder(o.output_dir / "batch", stamp);
    lock.emplace(out.dir);
    CreateNewFolder(out.dir, "logs");
    for (BatchEntry& e : entries) e.results_dir = fs::absolute(CreateNewFolder(o.output_dir / e.name, stamp)).string();
    m.created_utc = stamp;
    m.entries = std::move(entries);
  }
  std::vector<BatchEntry>& entries = m.entries;
  const int n = static_cast<int>(entries.size());
  const int jobs = o.jobs > 0 ? o.jobs : std::max(1, std::min(n, cores));
  const int threads = o.threads > 0 ? o.threads : std::max(1, cores / jobs);
  m.jobs = jobs;
  m.threads_per_study = threads;
  m.cores = cores;
  Write(out.dir, m);

  int to_run = 0;
  for (const BatchEntry& e : entries) to_run += e.Finished() ? 0 : 1;
  std::cerr << "batch " << out.dir.string() << ": " << n << " studies (" << n - to_run << " already finished), "
            << jobs << " at a time x " << threads << " thread" << (threads == 1 ? "" : "s") << " each = "
            << jobs * threads << " of " << cores << " cores"
            << (jobs * threads > cores ? " (oversubscribed: expect each study to run slower)" : "") << '\n';

  struct sigaction sa {}, old_int {}, old_term {};
  sa.sa_handler = OnBatchInterrupt;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, &old_int);
  sigaction(SIGTERM, &sa, &old_term);

  std::map<pid_t, int> running;  // pid -> entry
  std::map<int, std::chrono::steady_clock::time_point> started;
  bool forwarded = false;
  int next = 0, done = n - to_run;
  for (;;) {
    while (!InterruptRequested() && static_cast<int>(running.size()) < jobs && next < n) {
      const int k = next++;
      if (entries[k].Finished()) continue;
      const fs::path log = out.dir / "logs" / (std::to_string(k) + "-" + entries[k].name + ".log");
      running[Launch(o, entries[k], threads, log)] = k;
      started[k] = std::chrono::steady_clock::now();
    }
    if (running.empty()) break;
    if (InterruptRequested() && !forwarded) {
      for (const auto& [pid, k] : running) kill(pid, SIGINT);
      forwarded = true;
      std::cerr << "batch: stopping; the running studies record what they finished\n";
    }
    int status = 0;
    const pid_t pid = waitpid(-1, &status, 0);
    if (pid < 0) continue;  // EINTR: a signal arrived; pass it on above
    const auto it = running.find(pid);
    if (it == running.end()) continue;
    const int k = it->second;
    running.erase(it);
    BatchEntry& e = entries[k];
    e.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -WTERMSIG(status);
    e.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - started[k]).count();
    Summarise(e);
    Write(out.dir, m);
    std::cerr << "[" << ++done << "/" << n << "] " << e.name << ": " << Outcome(*e.exit_code) << " ("
              << CellText(*e.wall_time_s) << " s)\n";
  }
  sigaction(SIGINT, &old_int, nullptr);
  sigaction(SIGTERM, &old_term, nullptr);

  WriteAtomically(out.dir / "batch.md", "# Batch " + out.dir.filename().string() + "\n\n" + BatchTable(m, true));
  bool any_finished = false;
  for (const BatchEntry& e : entries) any_finished = any_finished || fs::exists(fs::path(e.results_dir) / "summary.json");
  if (any_finished) WriteReport({out.dir}, out.dir / "report.html", false);  // the studies side by side
  bool interrupted = false, internal = false, failed = false, infeasible = false, bad = false;
  for (const BatchEntry& e : entries) {
    const int code = e.exit_code.value_or(kExitInterrupted);
    interrupted = interrupted || code == kExitInterrupted;
    internal = internal || code == kExitInternal || code < 0;  // killed by a signal: a failure, resumable
    bad = bad || code == kExitBadInput || code == kExitUnavailable;
    failed = failed || code == kExitSolverFailed;
    infeasible = infeasible || code == kExitNoFeasible;
  }
  out.exit_code = interrupted ? kExitInterrupted
                  : internal  ? kExitInternal
                  : bad       ? kExitBadInput
                  : failed    ? kExitSolverFailed
                  : infeasible ? kExitNoFeasible
                               : kExitOk;
  return out;
}

}  // namespace rehabopt
