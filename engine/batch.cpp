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

// A finished entry needs no rerun: it ended with an outcome, not a stop or a crash.
bool Finished(const json& entry) {
  if (!entry.contains("exit_code")) return false;
  const int code = entry["exit_code"];
  return code == kExitOk || code == kExitSolverFailed || code == kExitNoFeasible;
}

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
pid_t Launch(const BatchOptions& o, const json& entry, int threads, const fs::path& log) {
  std::vector<std::string> args{o.executable.string(), "run"};
  const fs::path results = entry["results_dir"].get<std::string>();
  if (fs::exists(results / EvaluationRecord::kFileName)) {
    args.insert(args.end(), {"--resume", results.string()});
  } else {
    // Started but nothing recorded: start again in the same (emptied) folder.
    std::error_code ec;
    for (const auto& file : fs::directory_iterator(results, ec)) {
      if (file.path().filename() != FolderLock::kFileName) fs::remove_all(file.path(), ec);
    }
    args.insert(args.end(), {entry["file"].get<std::string>(), "--results-dir", results.string()});
    if (entry["sweep_point"].get<int>() >= 0) args.insert(args.end(), {"--sweep-point", entry["sweep_point"].dump()});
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

// The best feasible reported point of a summary (not the reference), or null.
json BestPoint(const json& summary) {
  const bool maximize = summary["objective"]["sense"] == "maximize";
  json best;
  for (const json& p : summary.value("points", json::array())) {
    if (p.value("reference", false) || !p.value("feasible", false) || !p.contains("objective")) continue;
    const double v = p["objective"];
    if (best.is_null() || (maximize ? v > best["objective"].get<double>() : v < best["objective"].get<double>())) best = p;
  }
  return best;
}

void Summarise(json& entry) {
  const fs::path file = fs::path(entry["results_dir"].get<std::string>()) / "summary.json";
  if (!fs::exists(file)) return;
  const json s = ReadJsonFile(file);
  json c{{"objective", s["objective"]}};
  if (s["study"].contains("sweep")) c["sweep"] = s["study"]["sweep"];
  int evaluations = 0;
  for (const json& r : s.value("runs", json::array())) evaluations += r["evaluations"].get<int>();
  c["evaluations"] = evaluations;
  if (json best = BestPoint(s); !best.is_null()) c["best"] = best;
  for (const json& p : s.value("points", json::array())) {
    if (p.value("reference", false)) c["reference"] = p;
  }
  entry["result"] = c;
}


// SIGINT/SIGTERM: stop starting studies, pass the stop on to the running ones.
extern "C" void OnBatchInterrupt(int) { RequestInterrupt(); }

}  // namespace

std::string BatchTable(const json& manifest, bool markdown) {
  std::vector<std::string> design, swept;  // of any entry, in first-seen order
  std::set<std::string> seen;
  bool any_reference = false;
  for (const json& e : manifest["entries"]) {
    if (e.contains("result") && e["result"].contains("sweep")) {
      for (const auto& [name, v] : e["result"]["sweep"].items()) {
        if (seen.insert("sweep:" + name).second) swept.push_back(name);
      }
    }
    if (!e.contains("result") || !e["result"].contains("best")) continue;
    for (const auto& [name, v] : e["result"]["best"]["design"].items()) {
      if (seen.insert(name).second) design.push_back(name);
    }
    any_reference = any_reference || e["result"].contains("reference");
  }
  std::vector<std::vector<std::string>> rows{{"study"}};
  for (const auto& k : swept) rows[0].push_back("swept " + k);
  for (const char* c : {"outcome", "objective", "best"}) rows[0].push_back(c);
  if (any_reference) rows[0].push_back("reference");
  rows[0].push_back("found by");
  for (const auto& d : design) rows[0].push_back(d);
  rows[0].push_back("evaluations");
  rows[0].push_back("wall time (s)");
  for (const json& e : manifest["entries"]) {
    const json r = e.value("result", json::object());
    std::vector<std::string> row{e["name"]};
    for (const auto& k : swept) row.push_back(r.contains("sweep") ? CellText(r["sweep"].value(k, json())) : "-");
    row.push_back(e.contains("exit_code") ? Outcome(e["exit_code"]) : "not run");
    const json best = r.value("best", json());
    row.push_back(r.contains("objective") ? r["objective"]["sense"].get<std::string>() + " " +
                                                r["objective"]["metric"].get<std::string>()
                                          : "-");
    row.push_back(best.is_null() ? "-" : CellText(best["objective"]));
    if (any_reference) row.push_back(r.contains("reference") ? CellText(r["reference"].value("objective", json())) : "-");
    row.push_back(best.is_null() ? "-" : CellText(best["label"]));
    for (const auto& d : design) row.push_back(best.is_null() ? "-" : CellText(best["design"].value(d, json())));
    row.push_back(r.contains("evaluations") ? std::to_string(r["evaluations"].get<int>()) : "-");
    row.push_back(e.contains("wall_time_s") ? CellText(e["wall_time_s"]) : "-");
    rows.push_back(row);
  }
  return RenderTable(rows, markdown);
}

BatchOutcome RunBatch(const BatchOptions& o) {
  BatchOutcome out;
  json& m = out.manifest;
  const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  std::optional<FolderLock> lock;  // one batch process per batch folder
  if (!o.resume.empty()) {
    out.dir = o.resume;
    lock.emplace(out.dir);
    m = ReadJsonFile(out.dir / "batch.json");
  } else {
    if (o.studies.empty()) throw RecordError("batch: no study files");
    // Every file is checked before anything runs.
    std::vector<std::string> issues;
    json entries = json::array();
    std::map<std::string, fs::path> folders;
    const std::string stamp = UtcNow("%Y%m%dT%H%M%SZ");
    for (const fs::path& file : o.studies) {
      try {
        const std::vector<Study> studies = LoadStudies(file);
        for (std::size_t k = 0; k < studies.size(); ++k) {
          const std::string& name = studies[k].name;
          if (folders.count(name)) {
            issues.push_back(file.string() + ": study '" + name + "' is already in this batch (from " +
                             folders[name].string() + "); each study needs its own name");
            continue;
          }
          folders[name] = file;
          entries.push_back({{"file", fs::absolute(file).string()},
                             {"sweep_point", studies.size() > 1 ? static_cast<int>(k) : -1},
                             {"name", name}});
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
    for (json& e : entries) e["results_dir"] = fs::absolute(CreateNewFolder(o.output_dir / e["name"].get<std::string>(), stamp)).string();
    m = {{"created_utc", stamp}, {"entries", entries}};
  }
  json& entries = m["entries"];
  const int n = static_cast<int>(entries.size());
  const int jobs = o.jobs > 0 ? o.jobs : std::max(1, std::min(n, cores));
  const int threads = o.threads > 0 ? o.threads : std::max(1, cores / jobs);
  m["jobs"] = jobs;
  m["threads_per_study"] = threads;
  m["cores"] = cores;
  WriteAtomically(out.dir / "batch.json", m.dump(2) + "\n");

  int to_run = 0;
  for (const json& e : entries) to_run += Finished(e) ? 0 : 1;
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
      if (Finished(entries[k])) continue;
      const fs::path log = out.dir / "logs" / (std::to_string(k) + "-" + entries[k]["name"].get<std::string>() + ".log");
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
    json& e = entries[k];
    e["exit_code"] = WIFEXITED(status) ? WEXITSTATUS(status) : -WTERMSIG(status);
    e["wall_time_s"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - started[k]).count();
    Summarise(e);
    WriteAtomically(out.dir / "batch.json", m.dump(2) + "\n");
    std::cerr << "[" << ++done << "/" << n << "] " << e["name"].get<std::string>() << ": "
              << Outcome(e["exit_code"]) << " (" << CellText(e["wall_time_s"]) << " s)\n";
  }
  sigaction(SIGINT, &old_int, nullptr);
  sigaction(SIGTERM, &old_term, nullptr);

  WriteAtomically(out.dir / "batch.md", "# Batch " + out.dir.filename().string() + "\n\n" + BatchTable(m, true));
  bool any_finished = false;
  for (const json& e : entries) any_finished = any_finished || fs::exists(fs::path(e["results_dir"].get<std::string>()) / "summary.json");
  if (any_finished) WriteReport({out.dir}, out.dir / "report.html", false);  // the studies side by side
  bool interrupted = false, internal = false, failed = false, infeasible = false, bad = false;
  for (const json& e : entries) {
    const int code = e.value("exit_code", kExitInterrupted);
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
