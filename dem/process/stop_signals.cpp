// SIGINT/SIGTERM as a stop request (chute/process/stop_signals.hpp).
#include "chute/process/stop_signals.hpp"

namespace chute::process {
namespace {

volatile std::sig_atomic_t g_stop = 0;
extern "C" void chute_process_on_stop_signal(int s) {
  g_stop = s;
}

} // namespace

StopSignals::StopSignals() noexcept {
  g_stop = 0;
  struct sigaction sa {};
  sa.sa_handler = chute_process_on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, &old_int_);
  sigaction(SIGTERM, &sa, &old_term_);
}

StopSignals::~StopSignals() {
  sigaction(SIGINT, &old_int_, nullptr);
  sigaction(SIGTERM, &old_term_, nullptr);
}

const volatile std::sig_atomic_t* StopSignals::flag() noexcept {
  return &g_stop;
}

} // namespace chute::process
