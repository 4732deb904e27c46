#pragma once
// SIGINT and SIGTERM as a request to stop: while a StopSignals lives, they only record the
// signal (no SA_RESTART, so sleeps wake up) and the program winds down at its next safe point
// (a run writes a checkpoint, a sweep forwards the signal to its children). The previous
// handlers come back when it goes out of scope. One at a time per process.
#include <csignal>

namespace chute::process {

class StopSignals {
public:
  StopSignals() noexcept; ///< also forgets a signal received before
  ~StopSignals();
  StopSignals(const StopSignals&) = delete;
  StopSignals& operator=(const StopSignals&) = delete;

  /// The signal received, 0 while none was; set asynchronously (the run loop reads it).
  static const volatile std::sig_atomic_t* flag() noexcept;
  static int received() noexcept { return *flag(); }

private:
  struct sigaction old_int_ {
  }, old_term_{};
};

} // namespace chute::process
