#include "engine/evaluation_ranks.hpp"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <cstring>
#include <optional>
#include <stdexcept>
#include <thread>

#include "engine/rank_messages.hpp"
#include "evaluators/monte_carlo.hpp"
#include "solvers/solver.hpp"

namespace rehabopt {
namespace {

// One chunk of a batch: points [first, first + count).
struct Chunk {
  std::int64_t batch = 0, first = 0, count = 0;
};

// Evaluates points [begin, end) of xs into `out`, skipping the rest once interrupted. A
// failed or throwing evaluation is left undone: the solver's own path computes it again,
// under its retry and failure policy, as on one rank.
void ComputeRange(const std::vector<Eigen::VectorXd>& xs, std::size_t begin, std::size_t end,
                  const EvaluationRanks::Compute& compute, bool concurrent, SpreadValues& out) {
  auto one = [&](std::size_t i) {
    if (InterruptRequested()) return;
    const auto t0 = std::chrono::steady_clock::now();
    try {
      compute(std::span<const double>(xs[i].data(), static_cast<std::size_t>(xs[i].size())), out.values[i]);
    } catch (...) {
      return;
    }
    out.seconds[i] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    out.done[i] = out.values[i].status.ok() ? 1 : 0;
  };
  if (concurrent) {
    tbb::parallel_for(begin, end, one);
  } else {
    for (std::size_t i = begin; i < end; ++i) one(i);
  }
}

SpreadValues Sized(std::size_t n) {
  SpreadValues s;
  s.values.resize(n);
  s.seconds.assign(n, 0.0);
  s.done.assign(n, 0);
  return s;
}

std::string ValuesMessage(const Chunk& c, const SpreadValues& v) {
  Bytes b;
  b.Put(c.batch);
  b.Put(c.first);
  b.Put(c.count);
  for (std::int64_t i = 0; i < c.count; ++i) {
    const auto k = static_cast<std::size_t>(i);
    b.Put(static_cast<std::int64_t>(v.done[k]));
    if (!v.done[k]) continue;
    b.Put(v.seconds[k]);
    b.Put(v.values[k].objective);
    b.Put(v.values[k].constraints);
    b.Put(v.values[k].residuals);
    b.Put(v.values[k].outputs);
  }
  return b.data();
}

// Rank r's share of pieces [0, pieces) begins here; ranks share them in rank order.
long long ShareStart(long long pieces, int r, int ranks) { return pieces * r / ranks; }

// No sharing while a share is computed: a design that TBB runs on this thread as it waits
// inside the share (another task of an outer loop) is evaluated here, whole.
class WithoutSharing {
 public:
  WithoutSharing() : saved_(ThreadPieceSharing()) { ThreadPieceSharing() = nullptr; }
  ~WithoutSharing() { ThreadPieceSharing() = saved_; }
  WithoutSharing(const WithoutSharing&) = delete;
  WithoutSharing& operator=(const WithoutSharing&) = delete;

 private:
  PieceSharing* saved_;
};

// Thrown out of an evaluation together that cannot finish. Not a std::exception, so that
// nothing on the way takes it for a failed evaluation.
struct Abandoned {};

Bytes Header(std::int64_t together, std::int64_t call) {
  Bytes b;
  b.Put(together);
  b.Put(call);
  return b;
}

// Rank 0's side of a design evaluated together: its own share, then the others'.
class LeadSharing final : public PieceSharing {
 public:
  LeadSharing(MpiRanks& ranks, std::int64_t together)
      : ranks_(ranks), together_(together), in_(static_cast<std::size_t>(ranks.size()), 1) {
    in_[0] = 0;
  }
  bool abandoned() const { return abandoned_; }

  EventCounts Count(long long pieces, const CountPieces& count) override {
    const std::int64_t call = Begin();
    const int n = ranks_.size();
    EventCounts total = Local(count, 0, ShareStart(pieces, 1, n));
    Collect(call, [&](int r, Bytes* share) {
      const EventCounts c = share ? share->Counts() : Local(count, ShareStart(pieces, r, n), ShareStart(pieces, r + 1, n));
      total.samples += c.samples;
      for (int e = 0; e < 8; ++e) total.hits[e] += c.hits[e];
    });
    Bytes all = Header(together_, call);
    all.Put(total);
    SendToThoseIn(all);
    return total;
  }

  void Gather(long long pieces, std::size_t piece_bytes, const FillPieces& fill, char* all) override {
    const std::int64_t call = Begin();
    const int n = ranks_.size();
    auto at = [&](int r) { return all + ShareStart(pieces, r, n) * static_cast<long long>(piece_bytes); };
    auto fill_here = [&](int r) {
      WithoutSharing local;
      fill(ShareStart(pieces, r, n), ShareStart(pieces, r + 1, n), at(r));
    };
    fill_here(0);
    Collect(call, [&](int r, Bytes* share) {
      if (share) {
        share->TakeBytes(at(r), static_cast<std::size_t>(at(r + 1) - at(r)));
      } else {
        fill_here(r);
      }
    });
    Bytes whole = Header(together_, call);
    whole.PutBytes(all, static_cast<std::size_t>(pieces) * piece_bytes);
    SendToThoseIn(whole);
  }

 private:
  std::int64_t Begin() {
    if (abandoned_) throw Abandoned{};
    return next_call_++;
  }
  static EventCounts Local(const CountPieces& count, long long first, long long last) {
    WithoutSharing local;
    return count(first, last);
  }
  // Waits for the share of `call` of every rank still in: take(r, share) for each, and
  // take(r, nullptr) for a rank whose evaluation ended without it (its share is then
  // computed here). An interrupt abandons the evaluation.
  template <class Take>
  void Collect(std::int64_t call, Take take) {
    std::vector<char> owed = in_;
    while (std::find(owed.begin(), owed.end(), 1) != owed.end()) {
      if (InterruptRequested()) {
        abandoned_ = true;
        throw Abandoned{};
      }
      const auto m = ranks_.Poll();
      if (!m) {
        PauseBetweenPolls();
        continue;
      }
      if (m->tag != kTagPieces && m->tag != kTagTogetherDone) continue;  // late replies of earlier work
      Bytes b(m->text);
      if (b.Int() != together_) continue;
      const auto r = static_cast<std::size_t>(m->from);
      if (m->tag == kTagTogetherDone) {
        in_[r] = 0;
        if (owed[r]) owed[r] = 0, take(m->from, nullptr);
      } else if (b.Int() == call && owed[r]) {
        owed[r] = 0;
        take(m->from, &b);
      }
    }
  }
  void SendToThoseIn(const Bytes& b) {
    for (int r = 1; r < ranks_.size(); ++r) {
      if (in_[static_cast<std::size_t>(r)]) ranks_.Send(r, kTagPiecesAll, b.data());
    }
  }

  MpiRanks& ranks_;
  std::int64_t together_;
  std::int64_t next_call_ = 0;
  std::vector<char> in_;  // the ranks still evaluating this design
  bool abandoned_ = false;
};

// A rank > 0's side: its share of each sum, then the whole from rank 0.
class FollowSharing final : public PieceSharing {
 public:
  FollowSharing(MpiRanks& ranks, std::int64_t together, bool& end) : ranks_(ranks), together_(together), end_(end) {}

  EventCounts Count(long long pieces, const CountPieces& count) override {
    const std::int64_t call = next_call_++;
    Bytes share = Header(together_, call);
    {
      WithoutSharing local;
      share.Put(count(ShareStart(pieces, ranks_.rank(), ranks_.size()), ShareStart(pieces, ranks_.rank() + 1, ranks_.size())));
    }
    ranks_.Send(0, kTagPieces, share.data());
    return Whole(call).Counts();
  }

  void Gather(long long pieces, std::size_t piece_bytes, const FillPieces& fill, char* all) override {
    const std::int64_t call = next_call_++;
    const long long first = ShareStart(pieces, ranks_.rank(), ranks_.size());
    const long long last = ShareStart(pieces, ranks_.rank() + 1, ranks_.size());
    char* mine = all + first * static_cast<long long>(piece_bytes);
    {
      WithoutSharing local;
      fill(first, last, mine);
    }
    Bytes share = Header(together_, call);
    share.PutBytes(mine, static_cast<std::size_t>(last - first) * piece_bytes);
    ranks_.Send(0, kTagPieces, share.data());
    Whole(call).TakeBytes(all, static_cast<std::size_t>(pieces) * piece_bytes);
  }

 private:
  // Rank 0's whole result of `call`; abandoned when rank 0's evaluation is over first.
  Bytes Whole(std::int64_t call) {
    for (;;) {
      const auto m = ranks_.Poll();
      if (!m) {
        PauseBetweenPolls();
        continue;
      }
      if (m->tag == kTagInterruptRun) RequestInterrupt();
      if (m->tag == kTagEndRun) end_ = true;
      if (m->tag == kTagEndRun) throw Abandoned{};
      if (m->tag != kTagPiecesAll && m->tag != kTagTogetherOver) continue;
      Bytes b(m->text);
      if (b.Int() != together_) continue;
      if (m->tag == kTagTogetherOver) throw Abandoned{};
      if (b.Int() == call) return b;
    }
  }

  MpiRanks& ranks_;
  std::int64_t together_;
  std::int64_t next_call_ = 0;
  bool& end_;
};

using Problems = std::vector<std::shared_ptr<const OptimizationProblem>>;

// A rank > 0 evaluates rank 0's design `message` with its shares; its value is rank 0's.
void FollowTogether(MpiRanks& ranks, const Problems& problems, const std::string& message, bool& end) {
  Bytes b(message);
  const std::int64_t together = b.Int();
  const std::int64_t which = b.Int();
  const bool with_jacobian = b.Int() != 0;
  const std::vector<double> x = b.Doubles();
  const OptimizationProblem* problem =
      which >= 0 && static_cast<std::size_t>(which) < problems.size() ? problems[static_cast<std::size_t>(which)].get() : nullptr;
  if (problem && static_cast<int>(x.size()) == problem->num_variables()) {
    FollowSharing sharing(ranks, together, end);
    ThreadPieceSharing() = &sharing;
    try {
      PointValue value;
      if (with_jacobian) {
        PointDerivatives d;
        d.Resize(problem->num_variables(), problem->num_constraints(), problem->num_residuals());
        problem->EvaluateWithGradient(x, value, d);
      } else {
        problem->Evaluate(x, value);
      }
    } catch (...) {  // rank 0 computes what this rank did not send
    }
    ThreadPieceSharing() = nullptr;
  }
  Bytes done;
  done.Put(together);
  ranks.Send(0, kTagTogetherDone, done.data());
}

}  // namespace

EvaluationRanks::EvaluationRanks(MpiRanks& ranks) : ranks_(ranks), mpi_thread_(std::this_thread::get_id()) {}

bool EvaluationRanks::Available() const {
  // The thread first: together_ is this thread's to read.
  return std::this_thread::get_id() == mpi_thread_ && ranks_.size() > 1 && !together_;
}

bool EvaluationRanks::EvaluateTogether(SharedProblem problem, std::span<const double> x, bool with_jacobian,
                                       const std::function<void()>& evaluate) {
  if (InterruptRequested()) return false;
  const std::int64_t together = next_together_++;
  Bytes b;
  b.Put(together);
  b.Put(static_cast<std::int64_t>(problem));
  b.Put(static_cast<std::int64_t>(with_jacobian));
  b.Put(std::vector<double>(x.begin(), x.end()));
  for (int r = 1; r < ranks_.size(); ++r) ranks_.Send(r, kTagTogether, b.data());
  LeadSharing sharing(ranks_, together);
  struct Installed {  // until the evaluation ends, however it ends
    EvaluationRanks& ranks;
    std::int64_t together;
    Installed(EvaluationRanks& r, LeadSharing& s, std::int64_t t) : ranks(r), together(t) {
      ranks.together_ = true;
      ThreadPieceSharing() = &s;
    }
    ~Installed() {
      ThreadPieceSharing() = nullptr;
      ranks.together_ = false;
      Bytes over;
      over.Put(together);
      for (int r = 1; r < ranks.ranks_.size(); ++r) ranks.ranks_.Send(r, kTagTogetherOver, over.data());
    }
  } installed(*this, sharing, together);
  try {
    evaluate();
  } catch (const Abandoned&) {
    return false;
  }
  if (sharing.abandoned()) return false;
  ++evaluated_together_;
  return true;
}

EvaluationRanks::~EvaluationRanks() {
  for (int r = 1; r < ranks_.size(); ++r) ranks_.Send(r, kTagEndRun, "");
}

void EvaluationRanks::Announce(const std::filesystem::path& resolved_file, const std::string& key) {
  Bytes b;
  b.Put(key);
  b.Put(resolved_file.string());
  for (int r = 1; r < ranks_.size(); ++r) ranks_.Send(r, kTagStudy, b.data());
}

SpreadValues EvaluationRanks::Evaluate(const std::vector<Eigen::VectorXd>& xs, const Compute& compute,
                                       bool concurrent) {
  const auto n = static_cast<std::int64_t>(xs.size());
  SpreadValues out = Sized(xs.size());
  if (n == 0) return out;
  const std::int64_t batch = next_batch_++;
  // Chunks small enough that the ranks even out, large enough that a message carries work.
  const std::int64_t chunk = std::max<std::int64_t>(1, n / (8 * ranks_.size()));
  const std::int64_t chunks = (n + chunk - 1) / chunk;
  std::atomic<std::int64_t> next{0};
  auto take = [&]() -> std::optional<Chunk> {
    const std::int64_t c = next.fetch_add(1);
    if (c >= chunks) return std::nullopt;
    return Chunk{batch, c * chunk, std::min(chunk, n - c * chunk)};
  };
  // This rank's share on a thread of its own: MPI stays on this one.
  std::thread local([&] {
    while (!InterruptRequested()) {
      const auto c = take();
      if (!c) break;
      ComputeRange(xs, static_cast<std::size_t>(c->first), static_cast<std::size_t>(c->first + c->count), compute,
                   concurrent, out);
    }
  });
  std::vector<std::optional<Chunk>> outstanding(static_cast<std::size_t>(ranks_.size()));
  bool told_interrupt = false;
  for (;;) {
    bool busy = false;
    for (int r = 1; r < ranks_.size() && !InterruptRequested(); ++r) {
      if (outstanding[r]) continue;
      const auto c = take();
      if (!c) break;
      Bytes b;
      b.Put(c->batch);
      b.Put(c->first);
      b.Put(c->count);
      b.Put(static_cast<std::int64_t>(xs[0].size()));
      for (std::int64_t i = c->first; i < c->first + c->count; ++i) {
        for (Eigen::Index j = 0; j < xs[i].size(); ++j) b.Put(xs[i](j));
      }
      ranks_.Send(r, kTagPoints, b.data());
      outstanding[r] = c;
      busy = true;
    }
    if (InterruptRequested() && !told_interrupt) {  // the other ranks may not have had the signal
      for (int r = 1; r < ranks_.size(); ++r) ranks_.Send(r, kTagInterruptRun, "");
      told_interrupt = true;
    }
    while (const auto m = ranks_.Poll()) {
      if (m->tag != kTagValues) continue;
      busy = true;
      Bytes b(m->text);
      const std::int64_t of = b.Int(), first = b.Int(), count = b.Int();
      if (of != batch) continue;  // a late reply to an interrupted batch
      outstanding[m->from].reset();
      for (std::int64_t i = first; i < first + count; ++i) {
        if (!b.Int()) continue;
        const auto k = static_cast<std::size_t>(i);
        out.seconds[k] = b.Double();
        PointValue& v = out.values[k];
        v.objective = b.Double();
        v.constraints = b.Doubles();
        v.residuals = b.Doubles();
        v.outputs = b.Doubles();
        out.done[k] = 1;
      }
    }
    const bool waiting = std::any_of(outstanding.begin(), outstanding.end(), [](const auto& c) { return c.has_value(); });
    if (!waiting && (next.load() >= chunks || InterruptRequested())) break;
    if (!busy) PauseBetweenPolls();
  }
  local.join();
  points_spread_ += std::count(out.done.begin(), out.done.end(), 1);
  return out;
}

void ServeEvaluations(MpiRanks& ranks, const ProblemLoader& load) {
  RankStudy study;
  const OptimizationProblem* problem = nullptr;  // the study's own
  std::optional<std::thread> computing;
  std::atomic<bool> finished{false};
  Chunk chunk;
  std::vector<Eigen::VectorXd> xs;
  SpreadValues values;
  bool end = false;
  while (!end || computing) {
    bool busy = false;
    if (computing && finished.load()) {
      computing->join();
      computing.reset();
      ranks.Send(0, kTagValues, ValuesMessage(chunk, values));
      busy = true;
    }
    if (const auto m = ranks.Poll()) {
      busy = true;
      if (m->tag == kTagStudy) {
        Bytes b(m->text);
        const std::string key = b.Text();
        study = load(b.Text(), key);
        problem = study.problems.empty() ? nullptr : study.problems[0].get();
      } else if (m->tag == kTagPoints && problem && !computing) {
        Bytes b(m->text);
        chunk = {b.Int(), b.Int(), b.Int()};
        const auto dim = static_cast<Eigen::Index>(b.Int());
        xs.assign(static_cast<std::size_t>(chunk.count), Eigen::VectorXd(dim));
        for (auto& x : xs) {
          for (Eigen::Index j = 0; j < dim; ++j) x(j) = b.Double();
        }
        values = Sized(xs.size());
        finished = false;
        computing.emplace([&] {
          ComputeRange(
              xs, 0, xs.size(), [&](std::span<const double> x, PointValue& v) { problem->Evaluate(x, v); },
              problem->thread_safe(), values);
          finished = true;
        });
      } else if (m->tag == kTagTogether || m->tag == kTagStart) {
        if (computing) {  // a chunk of an interrupted batch: finish it first
          computing->join();
          computing.reset();
          ranks.Send(0, kTagValues, ValuesMessage(chunk, values));
        }
        // A start with no study to solve it on fails here, and rank 0 solves it.
        if (m->tag == kTagTogether) FollowTogether(ranks, study.problems, m->text, end);
        if (m->tag == kTagStart) FollowStart(ranks, study.solve_start, m->text, end);
      } else if (m->tag == kTagInterruptRun) {
        RequestInterrupt();
      } else if (m->tag == kTagEndRun) {
        end = true;
      }
    }
    if (!busy) PauseBetweenPolls();
  }
}

}  // namespace rehabopt
