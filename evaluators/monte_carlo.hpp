#pragma once
// The Monte-Carlo engine the workspace evaluators share (DESIGN.md): TBB over fixed-size
// blocks of samples; block b draws from its own counter-based stream (seed, b), so the
// same seed gives the same counts for any thread count.
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include <array>
#include <cmath>
#include <cstdint>

namespace rehabopt {

// SplitMix64 over a counter: stream (seed, stream) is a bijective hash of its position.
class CounterRng {
 public:
  CounterRng(std::uint64_t seed, std::uint64_t stream) : state_(Mix(seed ^ Mix(stream + 0x632be59bd9b4e019ULL))) {}
  std::uint64_t Next() { return Mix(state_ += 0x9e3779b97f4a7c15ULL); }
  // Uniform in [0, 1) with 53 random bits.
  double Uniform() { return static_cast<double>(Next() >> 11) * 0x1.0p-53; }
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }

 private:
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

// classify_block(rng, n, events) sets events[0..n) for the n samples of one block, drawing
// them from rng in sample order (kernels that take several samples per call).
template <typename ClassifyBlock>
EventCounts CountEventsByBlock(long long samples, std::uint64_t seed, ClassifyBlock classify_block) {
  const long long blocks = (samples + kMonteCarloBlock - 1) / kMonteCarloBlock;
  EventCounts total = tbb::parallel_reduce(
      tbb::blocked_range<long long>(0, blocks), EventCounts{},
      [&](const tbb::blocked_range<long long>& range, EventCounts acc) {
        std::array<unsigned, kMonteCarloBlock> events;
        for (long long b = range.begin(); b != range.end(); ++b) {
          CounterRng rng(seed, static_cast<std::uint64_t>(b));
          const long long n = std::min(kMonteCarloBlock, samples - b * kMonteCarloBlock);
          classify_block(rng, n, events.data());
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
  return total;
}

// classify(rng, scratch) -> bit mask of the events of one sample. make_scratch() builds
// the per-block scratch (e.g. a robot's Data), so no state is shared between threads.
template <typename MakeScratch, typename Classify>
EventCounts CountEvents(long long samples, std::uint64_t seed, MakeScratch make_scratch, Classify classify) {
  return CountEventsByBlock(samples, seed, [&](CounterRng& rng, long long n, unsigned* events) {
    auto scratch = make_scratch();
    for (long long i = 0; i < n; ++i) events[i] = classify(rng, scratch);
  });
}

// Calls block(first, last, rng) for every block of samples [first, last), blocks in
// parallel, each with its own random stream: for kernels that take samples several at a time.
template <typename Block>
void ForEachBlock(long long samples, std::uint64_t seed, Block block) {
  const long long blocks = (samples + kMonteCarloBlock - 1) / kMonteCarloBlock;
  tbb::parallel_for(tbb::blocked_range<long long>(0, blocks), [&](const tbb::blocked_range<long long>& range) {
    for (long long b = range.begin(); b != range.end(); ++b) {
      CounterRng rng(seed, static_cast<std::uint64_t>(b));
      block(b * kMonteCarloBlock, std::min(samples, (b + 1) * kMonteCarloBlock), rng);
    }
  });
}

// Calls sample(index, rng, scratch) for every sample, blocks in parallel; sample i always
// sees the same random numbers, so per-sample results (stored by index) are reproducible.
template <typename MakeScratch, typename Sample>
void ForEachSample(long long samples, std::uint64_t seed, MakeScratch make_scratch, Sample sample) {
  ForEachBlock(samples, seed, [&](long long first, long long last, CounterRng& rng) {
    auto scratch = make_scratch();
    for (long long i = first; i < last; ++i) sample(i, rng, scratch);
  });
}

}  // namespace rehabopt
