#include "engine/progress.hpp"

#include <unistd.h>

#include <cmath>
#include <cstdio>

namespace rehabopt {
namespace {
std::string Duration(double s) {
  char buf[32];
  if (s < 60) {
    std::snprintf(buf, sizeof buf, "%.0f s", s);
  } else if (s < 3600) {
    std::snprintf(buf, sizeof buf, "%d min %02d s", static_cast<int>(s / 60), static_cast<int>(s) % 60);
  } else {
    std::snprintf(buf, sizeof buf, "%d h %02d min", static_cast<int>(s / 3600), static_cast<int>(s / 60) % 60);
  }
  return buf;
}
}  // namespace

Progress::Mode Progress::ForStderr() { return isatty(STDERR_FILENO) ? Mode::kTerminal : Mode::kLines; }

Progress::Progress(Mode mode, std::string label, long long total, bool exact_total,
                   std::function<long long()> finished)
    : mode_(mode), label_(std::move(label)), total_(total), exact_(exact_total), finished_(std::move(finished)),
      start_(std::chrono::steady_clock::now()) {
  if (mode_ != Mode::kOff) ticker_ = std::thread([this] { Tick(); });
}

Progress::~Progress() {
  if (!ticker_.joinable()) return;
  {
    const std::lock_guard lock(mutex_);
    stop_ = true;
  }
  wake_.notify_one();
  ticker_.join();
  if (mode_ == Mode::kTerminal && drawn_) {
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    std::fprintf(stderr, "\r%s\033[K\n", Line(finished_(), s).c_str());
  }
}

// A terminal: the bar every 0.1 s from 0.5 s on (short runs draw nothing); lines: every 10 s.
void Progress::Tick() {
  const auto first = mode_ == Mode::kTerminal ? std::chrono::milliseconds(500) : std::chrono::milliseconds(10000);
  const auto every = mode_ == Mode::kTerminal ? std::chrono::milliseconds(100) : std::chrono::milliseconds(10000);
  std::unique_lock lock(mutex_);
  for (auto wait = first; !wake_.wait_for(lock, wait, [this] { return stop_; }); wait = every) {
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    const std::string line = Line(finished_(), seconds);
    if (mode_ == Mode::kTerminal) {
      std::fprintf(stderr, "\r%s\033[K", line.c_str());
      drawn_ = true;
    } else {
      std::fprintf(stderr, "progress: %s\n", line.c_str());
    }
    std::fflush(stderr);
  }
}

std::string Progress::Line(long long done, double seconds) const {
  const double rate = seconds > 0 ? static_cast<double>(done) / seconds : 0.0;
  char buf[160];
  std::string line = label_ + "  ";
  if (exact_ && total_ > 0) {
    const double share = std::min(1.0, static_cast<double>(done) / static_cast<double>(total_));
    if (mode_ == Mode::kTerminal) {
      const int width = 24, filled = static_cast<int>(std::lround(share * width));
      line += '[';
      line.append(filled, '#').append(width - filled, '.');
      line += "] ";
    }
    std::snprintf(buf, sizeof buf, "%lld/%lld evaluations (%.0f %%)", done, total_, 100 * share);
  } else if (total_ > 0) {
    std::snprintf(buf, sizeof buf, "%lld evaluations (budget %lld)", done, total_);
  } else {
    std::snprintf(buf, sizeof buf, "%lld evaluations", done);
  }
  line += buf;
  std::snprintf(buf, sizeof buf, ", %.3g/s, %s", rate, Duration(seconds).c_str());
  line += buf;
  if (exact_ && total_ > done && rate > 0) line += ", about " + Duration(static_cast<double>(total_ - done) / rate) + " left";
  return line;
}

}  // namespace rehabopt
