#include "engine/batch_slots.hpp"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstring>
#include <fstream>
#include <string_view>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "engine/files.hpp"
#include "engine/record.hpp"
#include "engine/run.hpp"
#include "solvers/solver.hpp"

extern char** environ;

namespace rehabopt {
namespace {
using nlohmann::json;
namespace fs = std::filesystem;

// This process's environment without the MPI launcher's variables: a study's run is a
// plain local run, not a member of the batch's MPI job.
std::vector<char*> EnvironmentWithoutMpi() {
  std::vector<char*> env;
  for (char** v = environ; *v; ++v) {
    const std::string_view var(*v);
    if (var.starts_with("OMPI_") || var.starts_with("PMIX_") || var.starts_with("PMI_")) continue;
    env.push_back(*v);
  }
  env.push_back(nullptr);
  return env;
}

// Launches one entry's run; its stdout and stderr go to the log. Its own process group:
// a Ctrl-C at the terminal reaches the batch, which passes it on exactly once. It stops
// (recording what it finished) if this process dies first.
pid_t Launch(const LaunchSettings& s, const EntryJob& job) {
  std::vector<std::string> args{s.executable.string(), "run"};
  const fs::path results = job.results_dir;
  if (fs::exists(results / EvaluationRecord::kFileName)) {
    args.insert(args.end(), {"--resume", results.string()});
  } else {
    // Started but nothing recorded: start again in the same (emptied) folder.
    std::error_code ec;
    for (const auto& file : fs::directory_iterator(results, ec)) {
      if (file.path().filename() != FolderLock::kFileName) fs::remove_all(file.path(), ec);
    }
    args.insert(args.end(), {job.file, "--results-dir", results.string()});
    if (job.sweep_point >= 0) args.insert(args.end(), {"--sweep-point", std::to_string(job.sweep_point)});
    if (job.seed) args.insert(args.end(), {"--seed", std::to_string(*job.seed)});
  }
  args.insert(args.end(), {"--threads", std::to_string(s.threads), "--progress", "lines", "--format", "json",
                           "--stop-with-parent", std::to_string(getpid())});
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);

  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, job.log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
  posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETPGROUP);
  posix_spawnattr_setpgroup(&attr, 0);
  pid_t pid = 0;
  std::vector<char*> env = EnvironmentWithoutMpi();
  const int rc = posix_spawn(&pid, argv[0], &actions, &attr, argv.data(), env.data());
  posix_spawn_file_actions_destroy(&actions);
  posix_spawnattr_destroy(&attr);
  if (rc != 0) throw std::runtime_error("cannot start " + s.executable.string() + ": " + std::strerror(rc));
  return pid;
}

json ToJson(const EntryJob& j) {
  json out{{"k", j.k}, {"file", j.file}, {"sweep_point", j.sweep_point}, {"results_dir", j.results_dir}, {"log", j.log}};
  if (j.seed) out["seed"] = *j.seed;
  return out;
}
EntryJob JobFromJson(const json& j) {
  EntryJob job{j.at("k"), j.at("file"), j.at("sweep_point"), j.at("results_dir"), j.at("log"), std::nullopt};
  if (j.contains("seed")) job.seed = j.at("seed").get<std::uint64_t>();
  return job;
}
json ToJson(const EntryEnd& e) {
  return {{"k", e.k}, {"exit_code", e.exit_code}, {"wall_time_s", e.wall_time_s}, {"rank", e.rank}, {"host", e.host}};
}
EntryEnd EndFromJson(const json& j) {
  return {j.at("k"), j.at("exit_code"), j.at("wall_time_s"), j.at("rank"), j.at("host")};
}
json ToJson(const RankShare& s) {
  return {{"rank", s.rank}, {"host", s.host}, {"slots", s.slots}, {"threads", s.threads}, {"cores", s.cores},
          {"ranks_on_host", s.ranks_on_host}};
}
RankShare ShareFromJson(const json& j) {
  return {j.at("rank"), j.at("host"), j.at("slots"), j.at("threads"), j.at("cores"), j.at("ranks_on_host")};
}

}  // namespace

LocalSlots::LocalSlots(LaunchSettings settings, int slots, int rank, std::string host)
    : settings_(std::move(settings)), slots_(slots), rank_(rank), host_(std::move(host)) {}

RankShare LocalSlots::Share(int ranks_on_host) const {
  return {rank_, host_, slots_, settings_.threads, HardwareCores(), ranks_on_host};
}

void LocalSlots::Start(const EntryJob& job) {
  try {
    running_[Launch(settings_, job)] = {job.k, std::chrono::steady_clock::now()};
  } catch (const std::exception& e) {  // the entry fails, the batch goes on
    std::ofstream(job.log, std::ios::app) << "batch: " << e.what() << '\n';
    not_started_.push_back({job.k, kExitInternal, 0.0, rank_, host_});
  }
}

std::vector<EntryEnd> LocalSlots::Reap() {
  std::vector<EntryEnd> ended = std::move(not_started_);
  not_started_.clear();
  for (;;) {
    int status = 0;
    const pid_t pid = waitpid(-1, &status, WNOHANG);
    if (pid <= 0) break;
    const auto it = running_.find(pid);
    if (it == running_.end()) continue;
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - it->second.started).count();
    ended.push_back({it->second.k, WIFEXITED(status) ? WEXITSTATUS(status) : -WTERMSIG(status), wall, rank_, host_});
    running_.erase(it);
  }
  return ended;
}

void LocalSlots::Interrupt() {
  if (interrupted_) return;
  interrupted_ = true;
  for (const auto& [pid, child] : running_) kill(pid, SIGINT);
}

BatchSlots::BatchSlots(LocalSlots& local, MpiRanks* ranks) : local_(local), ranks_(ranks) {
  const int size = ranks ? ranks->size() : 1;
  shares_.push_back(local.Share(ranks ? ranks->ranks_on_host() : 1));
  running_.assign(size, 0);
  shares_.resize(size);
  for (int told = 1; told < size;) {  // every rank says what it brings before anything starts
    if (const auto m = ranks->Poll()) {
      if (m->tag != kTagShare) continue;
      shares_[m->from] = ShareFromJson(json::parse(m->text));
      ++told;
    } else {
      if (InterruptRequested()) break;
      PauseBetweenPolls();
    }
  }
}

BatchSlots::~BatchSlots() {
  if (!Idle()) Interrupt();  // left by an error: what runs stops and records what it finished
}

StopOtherRanks::~StopOtherRanks() {
  for (int r = 1; ranks_ && r < ranks_->size(); ++r) ranks_->Send(r, kTagStop, "");
}

bool BatchSlots::HasFree() const {
  if (local_.Free() > 0) return true;
  for (std::size_t r = 1; r < shares_.size(); ++r) {
    if (Free(r) > 0) return true;
  }
  return false;
}

void BatchSlots::Start(const EntryJob& job) {
  if (local_.Free() > 0) return local_.Start(job);
  for (std::size_t r = 1; r < shares_.size(); ++r) {
    if (Free(r) == 0) continue;
    ranks_->Send(static_cast<int>(r), kTagJob, ToJson(job).dump());
    ++running_[r];
    return;
  }
  throw std::logic_error("BatchSlots::Start without a free slot");
}

bool BatchSlots::Idle() const {
  if (local_.Running() > 0) return false;
  for (std::size_t r = 1; r < running_.size(); ++r) {
    if (running_[r] > 0) return false;
  }
  return true;
}

std::vector<EntryEnd> BatchSlots::Wait() {
  const bool interrupted = InterruptRequested();
  for (;;) {
    std::vector<EntryEnd> ended = local_.Reap();
    while (ranks_) {
      const auto m = ranks_->Poll();
      if (!m) break;
      if (m->tag != kTagEnd) continue;
      ended.push_back(EndFromJson(json::parse(m->text)));
      --running_[m->from];
    }
    if (!ended.empty() || Idle() || InterruptRequested() != interrupted) return ended;
    PauseBetweenPolls();
  }
}

void BatchSlots::Interrupt() {
  local_.Interrupt();
  for (int r = 1; ranks_ && r < ranks_->size(); ++r) ranks_->Send(r, kTagInterrupt, "");
}

void RunBatchWorker(MpiRanks& ranks, LocalSlots& local) {
  ranks.Send(0, kTagShare, ToJson(local.Share(ranks.ranks_on_host())).dump());
  bool stop = false;
  while (!stop || local.Running() > 0) {
    bool busy = false;
    for (const EntryEnd& e : local.Reap()) {
      ranks.Send(0, kTagEnd, ToJson(e).dump());
      busy = true;
    }
    if (InterruptRequested()) local.Interrupt();  // a signal to this rank alone
    if (const auto m = ranks.Poll()) {
      busy = true;
      if (m->tag == kTagJob) {
        local.Start(JobFromJson(json::parse(m->text)));
      } else if (m->tag == kTagInterrupt) {
        local.Interrupt();
      } else if (m->tag == kTagStop) {
        stop = true;
      }
    }
    if (!busy) PauseBetweenPolls();
  }
}

}  // namespace rehabopt
