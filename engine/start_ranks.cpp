#include "engine/start_ranks.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <exception>
#include <mutex>
#include <optional>
#include <unordered_map>

#include "engine/rank_messages.hpp"

namespace rehabopt {
namespace {

// After an interrupt, how long rank 0 waits for the other ranks' starts to end (each ends
// after its current evaluation) before it ends the run without the rest. Short: when a
// rank was killed, mpirun gives the others about a second before it kills them too.
constexpr std::chrono::milliseconds kGraceAfterInterrupt{200};
// Between two looks for a message while starts are out: a rank > 0 waits for rank 0's
// answer before each evaluation, so both look often.
constexpr std::chrono::microseconds kShortPause{500};

// A rank > 0's record: rank 0's, through messages, asked before each evaluation (it has
// what the other starts computed, and in a resumed run what earlier sessions did). Only the
// MPI thread sends; an evaluation stored from another thread waits for the next one it
// stores, and one found from another thread is computed.
class RankZeroRecord final : public EvaluationStore {
 public:
  RankZeroRecord(MpiRanks& ranks, std::int64_t run, bool& end)
      : ranks_(ranks), run_(run), end_(end), mpi_thread_(std::this_thread::get_id()) {}

  bool Find(std::span<const double> x, PointValue& value) const override {
    {
      std::lock_guard lock(mutex_);
      // What this start computed before, as the record serves a repeated design.
      if (const auto it = values_.find(DesignKey(x)); it != values_.end()) {
        value = it->second;
        return true;
      }
    }
    return Ask(x, nullptr, value);
  }
  bool Has(std::span<const double> x) const override {
    std::lock_guard lock(mutex_);
    return values_.count(DesignKey(x)) > 0;
  }
  bool FindWithJacobian(std::span<const double> x, PointValue& value, Eigen::MatrixXd& jacobian) const override {
    return Ask(x, &jacobian, value);
  }
  void Store(const StudyProblem&, std::span<const double> x, const PointValue& value, double wall_seconds,
             const Eigen::MatrixXd* jacobian) override {
    Bytes b;
    b.Put(run_);
    b.Put(std::vector<double>(x.begin(), x.end()));
    b.Put(value);
    b.Put(wall_seconds);
    b.Put(static_cast<std::int64_t>(jacobian != nullptr));
    if (jacobian) b.Put(*jacobian);
    {
      std::lock_guard lock(mutex_);
      if (value.status.ok()) values_[DesignKey(x)] = value;
      unsent_.push_back(b.data());
    }
    Flush();
  }

  // Sends what waits to be sent, and takes in what rank 0 said meanwhile.
  void Flush() const {
    if (std::this_thread::get_id() != mpi_thread_) return;
    std::vector<std::string> out;
    {
      std::lock_guard lock(mutex_);
      out.swap(unsent_);
    }
    for (const std::string& m : out) ranks_.Send(0, kTagStartStore, m);
    while (const auto m = ranks_.Poll()) Heed(m->tag);
  }

 private:
  void Heed(int tag) const {
    if (tag == kTagInterruptRun) RequestInterrupt();
    if (tag == kTagEndRun) {
      end_ = true;
      RequestInterrupt();
    }
  }
  // Rank 0's record's value of x (with its Jacobian when `jacobian`).
  bool Ask(std::span<const double> x, Eigen::MatrixXd* jacobian, PointValue& value) const {
    if (end_ || std::this_thread::get_id() != mpi_thread_) return false;
    Flush();
    const std::int64_t request = next_request_++;
    Bytes q;
    q.Put(run_);
    q.Put(request);
    q.Put(static_cast<std::int64_t>(jacobian != nullptr));
    q.Put(std::vector<double>(x.begin(), x.end()));
    ranks_.Send(0, kTagStartFind, q.data());
    while (!end_) {
      const auto m = ranks_.Poll();
      if (!m) {
        std::this_thread::sleep_for(kShortPause);
        continue;
      }
      Heed(m->tag);
      if (m->tag != kTagStartFound) continue;
      Bytes a(m->text);
      if (a.Int() != run_ || a.Int() != request) continue;
      if (!a.Int()) return false;
      value = a.Value();
      if (jacobian) *jacobian = a.Matrix();
      return true;
    }
    return false;
  }

  MpiRanks& ranks_;
  std::int64_t run_;
  bool& end_;
  std::thread::id mpi_thread_;
  mutable std::int64_t next_request_ = 0;
  mutable std::mutex mutex_;
  std::unordered_map<std::string, PointValue> values_;  // this start's successes
  mutable std::vector<std::string> unsent_;
};

SolveResult NotSolved() {
  SolveResult r;
  r.termination = Termination::kInterrupted;
  r.message = "interrupted before this start was solved";
  return r;
}

}  // namespace

StartsOverRanks::StartsOverRanks(MpiRanks& ranks, int run, EvaluationStore& record, const StudyProblem& problem,
                                 long long& handed_out)
    : ranks_(ranks), run_(run), record_(record), problem_(problem), handed_out_(handed_out),
      mpi_thread_(std::this_thread::get_id()) {}

bool StartsOverRanks::SolveStarts(std::vector<SolveResult>& runs, const std::function<SolveResult(int)>& solve_here) {
  const int n = static_cast<int>(runs.size()), size = ranks_.size();
  if (std::this_thread::get_id() != mpi_thread_ || size < 2 || n < size) return false;
  std::atomic<int> next{0};
  std::atomic<bool> stop{false};  // an error here: hand out nothing more
  std::vector<char> solved(static_cast<std::size_t>(n), 0);
  std::exception_ptr here_error, error;
  {
    // This rank's starts on a thread of its own: MPI stays on this one. Its evaluations
    // are off the MPI thread, so they are computed here alone.
    std::jthread here([&] {
      try {
        for (int i = 0; !InterruptRequested() && !stop && (i = next.fetch_add(1)) < n;) {
          runs[static_cast<std::size_t>(i)] = solve_here(i);
          solved[static_cast<std::size_t>(i)] = 1;
        }
      } catch (...) {
        here_error = std::current_exception();
        stop = true;
      }
    });
    std::vector<int> on_rank(static_cast<std::size_t>(size), -1);  // the start each rank solves
    std::optional<std::chrono::steady_clock::time_point> interrupted_at;
    try {
      for (;;) {
        bool busy = false;
        for (int r = 1; r < size && !InterruptRequested() && !stop; ++r) {
          if (on_rank[static_cast<std::size_t>(r)] >= 0) continue;
          const int i = next.fetch_add(1);
          if (i >= n) break;
          Bytes b;
          b.Put(run_);
          b.Put(static_cast<std::int64_t>(i));
          ranks_.Send(r, kTagStart, b.data());
          on_rank[static_cast<std::size_t>(r)] = i;
          busy = true;
        }
        if (InterruptRequested() && !interrupted_at) {  // the other ranks may not have had the signal
          for (int r = 1; r < size; ++r) ranks_.Send(r, kTagInterruptRun, "");
          interrupted_at = std::chrono::steady_clock::now();
        }
        while (const auto m = ranks_.Poll()) {
          if (m->tag != kTagStartFind && m->tag != kTagStartStore && m->tag != kTagStartDone) continue;
          busy = true;
          Bytes b(m->text);
          if (b.Int() != run_) continue;  // what an earlier run left
          if (m->tag == kTagStartFind) {
            const std::int64_t request = b.Int();
            const bool with_jacobian = b.Int() != 0;
            const std::vector<double> x = b.Doubles();
            PointValue value;
            Eigen::MatrixXd jacobian;
            const bool found = with_jacobian ? record_.FindWithJacobian(x, value, jacobian) : record_.Find(x, value);
            Bytes a;
            a.Put(run_);
            a.Put(request);
            a.Put(static_cast<std::int64_t>(found));
            if (found) a.Put(value);
            if (found && with_jacobian) a.Put(jacobian);
            ranks_.Send(m->from, kTagStartFound, a.data());
          } else if (m->tag == kTagStartStore) {
            const std::vector<double> x = b.Doubles();
            const PointValue value = b.Value();
            const double seconds = b.Double();
            const bool with_jacobian = b.Int() != 0;
            const Eigen::MatrixXd jacobian = with_jacobian ? b.Matrix() : Eigen::MatrixXd();
            record_.Store(problem_, x, value, seconds, with_jacobian ? &jacobian : nullptr);
          } else {
            const auto i = static_cast<std::size_t>(b.Int());
            if (b.Int() && i < runs.size()) {  // else it failed there: solved here below
              runs[i] = b.Result();
              solved[i] = 1;
              ++handed_out_;
            }
            on_rank[static_cast<std::size_t>(m->from)] = -1;
          }
        }
        const bool waiting = std::any_of(on_rank.begin(), on_rank.end(), [](int i) { return i >= 0; });
        if (!waiting && (next.load() >= n || InterruptRequested() || stop)) break;
        if (interrupted_at && std::chrono::steady_clock::now() - *interrupted_at > kGraceAfterInterrupt) break;
        if (!busy) std::this_thread::sleep_for(kShortPause);
      }
    } catch (...) {  // the record cannot be written, or a message is not what its tag says
      stop = true;
      error = std::current_exception();
    }
  }
  if (here_error) std::rethrow_exception(here_error);
  if (error) std::rethrow_exception(error);
  for (int i = 0; i < n; ++i) {
    if (solved[static_cast<std::size_t>(i)]) continue;
    // A start a rank could not solve is solved here; one an interrupt left stays unsolved.
    runs[static_cast<std::size_t>(i)] = InterruptRequested() ? NotSolved() : solve_here(i);
  }
  return true;
}

void FollowStart(MpiRanks& ranks, const StartSolve& solve, const std::string& message, bool& end) {
  Bytes b(message);
  const std::int64_t run = b.Int(), start = b.Int();
  RankZeroRecord record(ranks, run, end);
  std::optional<SolveResult> result;
  try {
    result = solve(static_cast<int>(run), static_cast<int>(start), record);
  } catch (...) {  // rank 0 solves it
  }
  record.Flush();
  Bytes done;
  done.Put(run);
  done.Put(start);
  done.Put(static_cast<std::int64_t>(result.has_value()));
  if (result) done.Put(*result);
  ranks.Send(0, kTagStartDone, done.data());
}

}  // namespace rehabopt
