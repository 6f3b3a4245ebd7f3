#pragma once
// The Monte-Carlo engine the workspace evaluators share (DESIGN.md): TBB over fixed-size
// blocks of samples; block b draws from its own counter-based stream (seed, b), so the
// same seed gives the same counts for any thread count.
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include <array>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <functional>
#include <type_traits>
#include <vector>

#include "evaluators/interrupt.hpp"

namespace rehabopt {

// SplitMix64 over a counter: stream (seed, stream) is a bijective hash of its position.
class CounterRng {
 public:
  CounterRng(std::uint64_t seed, std::uint64_t stream) : state_(Mix(seed ^ Mix(stream + 0x632be59bd9b4e019ULL))) {}
  std::uint64_t Next() { return Mix(state_ += kIncrement); }
  // As if `draws` numbers had been drawn: the stream is a counter, so this is exact.
  void Skip(std::uint64_t draws) { state_ += draws * kIncrement; }
  // Uniform in [0, 1) with 53 random bits.
  double Uniform() { return static_cast<double>(Next() >> 11) * 0x1.0p-53; }
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }

 private:
  static constexpr std::uint64_t kIncrement = 0x9e3779b97f4a7c15ULL;
  static std::uint64_t Mix(std::uint64_t z) {
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }
  std::uint64_t state_;
};

// How many samples showed each of up to 8 events (bits of the classifier's result).
struct EventCounts {
  long long samples = 0;
  std::array<long long, 8> hits{};

  double Fraction(int event) const { return samples ? static_cast<double>(hits[event]) / samples : 0.0; }
  // Binomial standard error of Fraction(event).
  double StandardError(int event) const {
    const double p = Fraction(event);
    return samples ? std::sqrt(p * (1.0 - p) / samples) : 0.0;
  }
};

inline constexpr long long kMonteCarloBlock = 4096;
// Kernels that draw a fixed number of values per sample go to the threads in chunks of
// this many samples: a chunk starts its block's stream where its first sample's draws begin,
// so it sees the numbers the whole block would have given it. Finer than a block, so that
// a few thousand samples still split evenly between the threads.
inline constexpr long long kMonteCarloChunk = 512;

// The stream of sample `sample`'s block, skipped ahead to that sample's first draw.
inline CounterRng StreamAt(std::uint64_t seed, long long sample, int draws_per_sample) {
  const long long block = sample / kMonteCarloBlock;
  CounterRng rng(seed, static_cast<std::uint64_t>(block));
  rng.Skip(static_cast<std::uint64_t>((sample - block * kMonteCarloBlock) * draws_per_sample));
  return rng;
}

// Where the pieces (chunks or blocks) of one Monte-Carlo sum are computed. Normally all
// here. Under `mpirun ... rehabopt run` the engine installs a PieceSharing on the thread of
// one design's evaluation (engine/evaluation_ranks.hpp): each rank computes a contiguous
// share of the pieces, and every rank gets the whole result, so the result does not depend
// on the ranks. A sum must be called from the thread its evaluator's Eval runs on, not from
// inside the evaluator's own parallel loops.
class PieceSharing {
 public:
  virtual ~PieceSharing() = default;
  using CountPieces = std::function<EventCounts(long long first, long long last)>;
  // The counts of pieces [0, pieces), count(first, last) giving those of [first, last).
  virtual EventCounts Count(long long pieces, const CountPieces& count) = 0;
  using FillPieces = std::function<void(long long first, long long last, char* out)>;
  // Every piece's `piece_bytes` of results in `all` (pieces * piece_bytes), in piece order;
  // fill(first, last, out) writes those of [first, last) from `out`.
  virtual void Gather(long long pieces, std::size_t piece_bytes, const FillPieces& fill, char* all) = 0;
};

// The sharing installed on this thread, or null.
inline PieceSharing*& ThreadPieceSharing() {
  thread_local PieceSharing* sharing = nullptr;
  return sharing;
}

// A stop between the pieces of a sum: once RequestInterrupt is seen, the pieces left are
// skipped and Finish() throws EvaluationInterrupted, so that a stop waits for one piece per
// thread, not for the whole sum. A sum shared by MPI ranks is not cut short here: the ranks
// stop it together (engine/evaluation_ranks).
class PieceStop {
 public:
  explicit PieceStop(bool shared) : watch_(!shared) {}
  bool Skip() {
    if (watch_ && !cut_.load(std::memory_order_relaxed) && InterruptRequested()) cut_.store(true);
    return cut_.load(std::memory_order_relaxed);
  }
  // Also when every piece had started before the request: a kernel may end its piece early.
  void Finish() const {
    if (watch_ && InterruptRequested()) throw EvaluationInterrupted{};
  }

 private:
  bool watch_;
  std::atomic<bool> cut_{false};
};

// Calls range(first, last, rng) over [0, samples) in parallel, rng at sample `first`.
// draws_per_sample > 0: every sample draws exactly that many numbers, and the ranges are
// chunks; 0: the count varies, and the ranges are whole blocks. Cut short by an interrupt.
template <typename Range>
void ForEachRange(long long samples, std::uint64_t seed, int draws_per_sample, Range range) {
  const long long size = draws_per_sample > 0 ? kMonteCarloChunk : kMonteCarloBlock;
  const long long pieces = (samples + size - 1) / size;
  PieceStop stop(ThreadPieceSharing() != nullptr);
  tbb::parallel_for(tbb::blocked_range<long long>(0, pieces), [&](const tbb::blocked_range<long long>& r) {
    for (long long c = r.begin(); c != r.end() && !stop.Skip(); ++c) {
      CounterRng rng = StreamAt(seed, c * size, draws_per_sample);
      range(c * size, std::min(samples, (c + 1) * size), rng);
    }
  });
  stop.Finish();
}

// classify_range(rng, n, events) sets events[0..n) for n consecutive samples, drawing them
// from rng in sample order (kernels that take several samples per call); draws_per_sample
// as for ForEachRange.
template <typename ClassifyRange>
EventCounts CountEventsInRanges(long long samples, std::uint64_t seed, int draws_per_sample,
                                ClassifyRange classify_range) {
  const long long size = draws_per_sample > 0 ? kMonteCarloChunk : kMonteCarloBlock;
  const long long pieces = (samples + size - 1) / size;
  PieceSharing* const sharing = ThreadPieceSharing();
  PieceStop stop(sharing != nullptr);
  auto count = [&](long long first, long long last) {
    return tbb::parallel_reduce(
        tbb::blocked_range<long long>(first, last), EventCounts{},
        [&](const tbb::blocked_range<long long>& r, EventCounts acc) {
          std::array<unsigned, kMonteCarloBlock> events;
          for (long long c = r.begin(); c != r.end() && !stop.Skip(); ++c) {
            CounterRng rng = StreamAt(seed, c * size, draws_per_sample);
            const long long n = std::min(size, samples - c * size);
            classify_range(rng, n, events.data());
            for (long long i = 0; i < n; ++i) {
              for (int e = 0; e < 8; ++e) acc.hits[e] += (events[i] >> e) & 1u;
            }
            acc.samples += n;
          }
          return acc;
        },
        [](EventCounts a, const EventCounts& b) {  // integer sums: exact in any order
          a.samples += b.samples;
          for (int e = 0; e < 8; ++e) a.hits[e] += b.hits[e];
          return a;
        });
  };
  if (sharing) return sharing->Count(pieces, count);
  const EventCounts counts = count(0, pieces);
  stop.Finish();
  return counts;
}

// One result per chunk of kMonteCarloChunk samples over [0, samples), in chunk order:
// range(first, last, rng, result) for the samples [first, last) of one chunk, rng at
// `first`. Summing the results in their order gives a total that is the same for any
// number of threads or ranks.
template <typename Result, typename Range>
std::vector<Result> ChunkResults(long long samples, std::uint64_t seed, int draws_per_sample, Range range) {
  static_assert(std::is_trivially_copyable_v<Result>, "chunk results travel between ranks as bytes");
  const long long pieces = (samples + kMonteCarloChunk - 1) / kMonteCarloChunk;
  std::vector<Result> results(static_cast<std::size_t>(pieces));
  PieceSharing* const sharing = ThreadPieceSharing();
  PieceStop stop(sharing != nullptr);
  auto fill = [&](long long first, long long last, Result* out) {
    tbb::parallel_for(tbb::blocked_range<long long>(first, last), [&](const tbb::blocked_range<long long>& r) {
      for (long long c = r.begin(); c != r.end() && !stop.Skip(); ++c) {
        CounterRng rng = StreamAt(seed, c * kMonteCarloChunk, draws_per_sample);
        range(c * kMonteCarloChunk, std::min(samples, (c + 1) * kMonteCarloChunk), rng, out[c - first]);
      }
    });
  };
  if (sharing) {
    sharing->Gather(pieces, sizeof(Result), [&](long long first, long long last, char* out) {
      std::vector<Result> mine(static_cast<std::size_t>(last - first));
      fill(first, last, mine.data());
      if (!mine.empty()) std::memcpy(out, mine.data(), mine.size() * sizeof(Result));
    }, reinterpret_cast<char*>(results.data()));
  } else {
    fill(0, pieces, results.data());
    stop.Finish();
  }
  return results;
}

// classify(rng, scratch) -> bit mask of the events of one sample. make_scratch() builds
// the per-block scratch (e.g. a robot's Data), so no state is shared between threads.
template <typename MakeScratch, typename Classify>
EventCounts CountEvents(long long samples, std::uint64_t seed, MakeScratch make_scratch, Classify classify) {
  return CountEventsInRanges(samples, seed, 0, [&](CounterRng& rng, long long n, unsigned* events) {
    auto scratch = make_scratch();
    for (long long i = 0; i < n; ++i) events[i] = classify(rng, scratch);
  });
}

// Calls sample(index, rng, scratch) for every sample, blocks in parallel; sample i always
// sees the same random numbers, so per-sample results (stored by index) are reproducible.
template <typename MakeScratch, typename Sample>
void ForEachSample(long long samples, std::uint64_t seed, MakeScratch make_scratch, Sample sample) {
  ForEachRange(samples, seed, 0, [&](long long first, long long last, CounterRng& rng) {
    auto scratch = make_scratch();
    for (long long i = first; i < last; ++i) sample(i, rng, scratch);
  });
}

}  // namespace rehabopt
