#pragma once
// Progress of a long solver run on stderr: on a terminal a bar redrawn in place with the
// rate and the time left; otherwise (a log file, CI) a plain line every 10 s. A ticker
// thread draws it from a count of the evaluations that have finished (computed or served,
// on any thread), so a grid's parallel block shows as it goes and a quiet stretch still
// prints its line.
#include <chrono>
#include <condition_variable>
#include <functional>
#include <mutex>
#include <string>
#include <thread>

namespace rehabopt {

class Progress {
 public:
  enum class Mode { kOff, kTerminal, kLines };
  // kTerminal when stderr is a terminal, kLines otherwise.
  static Mode ForStderr();

  // `total`: how many evaluations the run makes (a sampling run), or its budget when
  // `exact_total` is false (an optimiser may stop earlier); 0 when unknown. `finished`:
  // the evaluations finished so far, called from the ticker thread (must be thread-safe).
  Progress(Mode mode, std::string label, long long total, bool exact_total, std::function<long long()> finished);
  ~Progress();  // stops the ticker; a terminal gets the final line
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

 private:
  void Tick();
  std::string Line(long long done, double seconds) const;

  Mode mode_;
  std::string label_;
  long long total_;
  bool exact_;
  std::function<long long()> finished_;
  bool drawn_ = false;
  std::chrono::steady_clock::time_point start_;
  std::mutex mutex_;
  std::condition_variable wake_;
  bool stop_ = false;
  std::thread ticker_;
};

}  // namespace rehabopt
