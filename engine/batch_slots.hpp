#pragma once
// Where a batch's entries run. Each process of a batch runs entries as child processes
// (`rehabopt run`, its own process group and log); under mpirun, rank 0 also hands entries
// out to the other ranks, whichever has a free slot first, so that a slow study holds up
// only its own slot. Nothing here reads or writes the manifest: that is the coordinator's.
#include <sys/types.h>

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "engine/mpi_ranks.hpp"

namespace rehabopt {

// One entry to run: what `rehabopt run` is given, and where its output goes.
struct EntryJob {
  int k = 0;  // the entry's index in the manifest
  std::string file;
  int sweep_point = -1;
  std::string results_dir;  // absolute
  std::string log;
  std::optional<std::uint64_t> seed;  // the batch's --seed, which the run is started with
};

// How one entry ended, and where it ran.
struct EntryEnd {
  int k = 0;
  int exit_code = 0;  // negative: killed by that signal
  double wall_time_s = 0;
  int rank = 0;
  std::string host;
};

// How this process starts its children.
struct LaunchSettings {
  std::filesystem::path executable;  // the rehabopt binary
  int threads = 1;  // worker threads per study
};

// What a rank tells the coordinator when it starts: its share of the machine.
struct RankShare {
  int rank = 0;
  std::string host;
  int slots = 0, threads = 0, cores = 0, ranks_on_host = 1;
};

// The entries this process runs itself, `slots` at a time.
class LocalSlots {
 public:
  LocalSlots(LaunchSettings settings, int slots, int rank, std::string host);
  int Free() const { return slots_ - Running(); }
  int Running() const { return static_cast<int>(running_.size() + not_started_.size()); }
  const LaunchSettings& settings() const { return settings_; }
  RankShare Share(int ranks_on_host) const;  // what these slots bring to a batch
  void Start(const EntryJob& job);  // an entry that cannot be started ends at once, failed
  std::vector<EntryEnd> Reap();  // the children that have ended, without waiting
  void Interrupt();              // Ctrl-C to each running child, once

 private:
  struct Child {
    int k;
    std::chrono::steady_clock::time_point started;
  };
  LaunchSettings settings_;
  int slots_, rank_;
  std::string host_;
  std::map<pid_t, Child> running_;
  std::vector<EntryEnd> not_started_;  // could not be launched: ended with kExitInternal
  bool interrupted_ = false;
};


// The coordinator's slots: its own, and with MPI every other rank's.
class BatchSlots {
 public:
  BatchSlots(LocalSlots& local, MpiRanks* ranks);  // waits for every rank's share
  ~BatchSlots();
  BatchSlots(const BatchSlots&) = delete;
  BatchSlots& operator=(const BatchSlots&) = delete;

  const std::vector<RankShare>& shares() const { return shares_; }  // rank 0 first
  bool HasFree() const;
  void Start(const EntryJob& job);  // on a free slot; the coordinator's own first
  bool Idle() const;                // nothing running anywhere
  // What ends next; returns early, maybe empty, when an interrupt is requested.
  std::vector<EntryEnd> Wait();
  void Interrupt();

 private:
  LocalSlots& local_;
  MpiRanks* ranks_;
  std::vector<RankShare> shares_;
  std::vector<int> running_;  // entries running on each rank > 0
  int Free(std::size_t rank) const { return shares_[rank].slots - running_[rank]; }
};

// Tells the other ranks that the batch is over, however it ended (an error in a study
// file included), so that none waits for work forever.
class StopOtherRanks {
 public:
  explicit StopOtherRanks(MpiRanks* ranks) : ranks_(ranks) {}
  ~StopOtherRanks();
  StopOtherRanks(const StopOtherRanks&) = delete;
  StopOtherRanks& operator=(const StopOtherRanks&) = delete;

 private:
  MpiRanks* ranks_;
};

// Rank > 0 of `mpirun ... rehabopt batch`: runs what rank 0 sends until it says stop.
void RunBatchWorker(MpiRanks& ranks, LocalSlots& local);

// The message tags between the coordinator and the other ranks.
enum BatchTag : int { kTagShare = 1, kTagJob, kTagEnd, kTagInterrupt, kTagStop };

}  // namespace rehabopt
