#include "evaluators/interrupt.hpp"

#include <atomic>

namespace rehabopt {
namespace {
std::atomic<int> interrupt_signal{0};
static_assert(std::atomic<int>::is_always_lock_free, "RequestInterrupt must be async-signal-safe");
}  // namespace

void RequestInterrupt(int signal) noexcept {
  int none = 0;
  interrupt_signal.compare_exchange_strong(none, signal > 0 ? signal : 2);
}
void ClearInterrupt() noexcept { interrupt_signal.store(0); }
bool InterruptRequested() noexcept { return interrupt_signal.load(std::memory_order_relaxed) != 0; }
int InterruptSignal() noexcept { return interrupt_signal.load(); }

}  // namespace rehabopt
