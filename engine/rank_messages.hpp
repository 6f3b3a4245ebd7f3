#pragma once
// The messages between the ranks of one `mpirun ... rehabopt run`: their tags, and their
// contents as bytes (exact doubles, NaN and infinities included; no text round trip). A
// message that does not hold what its reader expects throws std::runtime_error.
#include <Eigen/Core>

#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

#include "evaluators/monte_carlo.hpp"
#include "solvers/solver.hpp"

namespace rehabopt {

enum RunTag : int {  // after the batch's tags (batch_slots.hpp)
  // The study, a batch of points and their values; rank 0 tells of an interrupt and of the end.
  kTagStudy = 11, kTagPoints, kTagValues, kTagInterruptRun, kTagEndRun,
  // A design evaluated together: rank 0 sends it, each rank its share of every Monte-Carlo
  // sum, rank 0 the whole sum back; rank 0 says when its evaluation is over, and a rank when
  // its own is.
  kTagTogether, kTagPieces, kTagPiecesAll, kTagTogetherOver, kTagTogetherDone,
  // A multi-start's start handed to a rank: rank 0 sends the start; the rank asks rank 0's
  // record for what a resumed run has, sends each evaluation it computes, then its result.
  kTagStart, kTagStartFind, kTagStartFound, kTagStartStore, kTagStartDone
};

class Bytes {
 public:
  Bytes() { data_.reserve(64); }  // (and GCC 12 then sees no null data() in the first insert)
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
  void Put(const EventCounts& c) {
    Put(static_cast<std::int64_t>(c.samples));
    for (long long h : c.hits) Put(static_cast<std::int64_t>(h));
  }
  void PutBytes(const char* p, std::size_t n) {
    Put(static_cast<std::int64_t>(n));
    Raw(p, n);
  }
  void Put(const Eigen::MatrixXd& m) {
    Put(static_cast<std::int64_t>(m.rows()));
    Put(std::vector<double>(m.data(), m.data() + m.size()));
  }
  void Put(const PointValue& v);
  void Put(const Evaluation& e);
  void Put(const SolveResult& r);  // what a local run of a multi-start gives: no starts of its own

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
  EventCounts Counts() {
    EventCounts c;
    c.samples = Int();
    for (long long& h : c.hits) h = Int();
    return c;
  }
  // Exactly n bytes into p.
  void TakeBytes(char* p, std::size_t n) {
    if (Count(1) != n) throw std::runtime_error("bad message");
    Take(p, n);
  }
  Eigen::MatrixXd Matrix();
  PointValue Value();
  Evaluation TakeEvaluation();
  SolveResult Result();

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

}  // namespace rehabopt
