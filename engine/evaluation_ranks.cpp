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

#include "solvers/solver.hpp"

namespace rehabopt {
namespace {

enum RunTag : int { kTagStudy = 11, kTagPoints, kTagValues, kTagInterruptRun, kTagEndRun };

// Points and values as bytes: exact doubles (NaN and infinities included), no text.
class Bytes {
 public:
  Bytes() = default;
  explicit Bytes(const std::string& data) : data_(data.begin(), data.end()) {}
  std::string data() const { return {data_.begin(), data_.end()}; }

  void Put(std::int64_t v) { Raw(&v, sizeof v); }
  void Put(double v) { Raw(&v, sizeof v); }
  void Put(const std::vector<double>& v) {
    Put(static_cast<std::int64_t>(v.size()));
    Raw(v.data(), v.size() * sizeof(double));
  }
  void Put(const std::string& s) {
    Put(static_cast<std::int64_t>(s.size()));
    data_.insert(data_.end(), s.begin(), s.end());
  }

  std::int64_t Int() { return Read<std::int64_t>(); }
  double Double() { return Read<double>(); }
  std::vector<double> Doubles() {
    std::vector<double> v(Count(sizeof(double)));
    Take(v.data(), v.size() * sizeof(double));
    return v;
  }
  std::string Text() {
    std::string s(Count(1), '\0');
    Take(s.data(), s.size());
    return s;
  }

 private:
  void Raw(const void* p, std::size_t n) {
    const auto* bytes = static_cast<const char*>(p);
    data_.insert(data_.end(), bytes, bytes + n);
  }
  template <class T>
  T Read() {
    T v{};
    Take(&v, sizeof v);
    return v;
  }
  std::size_t Count(std::size_t element) {
    const std::int64_t n = Int();
    if (n < 0 || static_cast<std::size_t>(n) > (data_.size() - at_) / element) throw std::runtime_error("bad message");
    return static_cast<std::size_t>(n);
  }
  void Take(void* p, std::size_t n) {
    if (n > data_.size() - at_) throw std::runtime_error("bad message");
    if (n == 0) return;  // an empty vector's data() may be null, which memcpy must not get
    std::memcpy(p, data_.data() + at_, n);
    at_ += n;
  }
  std::vector<char> data_;
  std::size_t at_ = 0;
};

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

}  // namespace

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
  return out;
}

void ServeEvaluations(MpiRanks& ranks, const ProblemLoader& load) {
  std::shared_ptr<const OptimizationProblem> problem;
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
        problem = load(b.Text(), key);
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
