#include "engine/progress.hpp"

#include <unistd.h>

#include <cmath>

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

Progress::Progress(Mode mode, std::string label, long long total, bool exact_total)
    : mode_(mode), label_(std::move(label)), total_(total), exact_(exact_total),
      start_(std::chrono::steady_clock::now()), last_(start_) {}

Progress::~Progress() {
  if (mode_ == Mode::kTerminal && drawn_) {
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    std::fprintf(stderr, "\r%s\033[K\n", Line(done_, s).c_str());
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

void Progress::Update(long long done) {
  done_ = done;
  if (mode_ == Mode::kOff) return;
  const auto now = std::chrono::steady_clock::now();
  const double since_last = std::chrono::duration<double>(now - last_).count();
  const double seconds = std::chrono::duration<double>(now - start_).count();
  if (mode_ == Mode::kTerminal) {
    if (since_last < 0.1 || seconds < 0.5) return;  // short runs draw nothing
    std::fprintf(stderr, "\r%s\033[K", Line(done, seconds).c_str());
    std::fflush(stderr);
    drawn_ = true;
  } else {
    if (since_last < 10.0) return;
    std::fprintf(stderr, "progress: %s\n", Line(done, seconds).c_str());
  }
  last_ = now;
}

}  // namespace rehabopt
