#pragma once
// A request to stop (Ctrl-C, SIGTERM, SIGHUP), seen by every layer that runs long: the
// solvers stop after their current evaluations, and a Monte-Carlo sum or an analysis stops
// between its chunks (the evaluation cut short is dropped, unrecorded). Async-signal-safe:
// a signal handler may call RequestInterrupt.
namespace rehabopt {

// `signal`: the signal that asked (the first one is kept), so that the process can end as
// interrupted by it (exit code 128 + signal).
void RequestInterrupt(int signal = 2 /* SIGINT */) noexcept;
void ClearInterrupt() noexcept;
bool InterruptRequested() noexcept;
// The first signal that asked for the interrupt; 0 when none did.
int InterruptSignal() noexcept;

// What an evaluation throws when an interrupt cut it short: it has no value, and is not
// recorded (a resumed run computes it). Not a std::exception: retries and failure policies,
// which catch those, must not see it.
struct EvaluationInterrupted {};

}  // namespace rehabopt
