#pragma once
// Progress of a long solver run on stderr: on a terminal a bar redrawn in place with the
// rate and the time left; otherwise (a log file, CI) a plain line every 10 s.
#include <chrono>
#include <cstdio>
#include <string>

namespace rehabopt {

class Progress {
 public:
  enum class Mode { kOff, kTerminal, kLines };
  // kTerminal when stderr is a terminal, kLines otherwise.
  static Mode ForStderr();

  // `total`: how many evaluations the run makes (a sampling run), or its budget when
  // `exact_total` is false (an optimiser may stop earlier); 0 when unknown.
  Progress(Mode mode, std::string label, long long total, bool exact_total);
  ~Progress();
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  void Update(long long done);  // cheap: draws at most 10 times a second

 private:
  std::string Line(long long done, double seconds) const;

  Mode mode_;
  std::string label_;
  long long total_;
  bool exact_;
  long long done_ = 0;
  bool drawn_ = false;
  std::chrono::steady_clock::time_point start_, last_;
};

}  // namespace rehabopt
