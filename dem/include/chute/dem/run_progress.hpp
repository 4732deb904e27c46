#pragma once
// Progress of a run. On a terminal: one line rewritten in place (\r) twice a second with
// simulated time / target, %, particle-steps per second, ETA, V_L and steady yes/no. Off a
// terminal (batch logs, CI): the same facts as a plain line every `interval_s` seconds
// (run.progress_interval, --progress-interval). quiet: nothing.
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <string>

namespace chute::dem {

struct ProgressState {
  double time = 0, target = 0;
  std::uint64_t particle_steps = 0; ///< cumulative, this process
  double v_l = 0;
  bool steady = false;
  bool averaging = false;
};

class Progress {
public:
  Progress(bool quiet, double interval_s, std::FILE* out = stderr);
  /// Cheap when nothing is due (one clock read).
  void update(const ProgressState& s, bool force = false);
  /// Ends the updating line (terminal) so later output starts on a fresh line.
  void finish();
  /// Formats one progress line (tests, logs).
  static std::string line(const ProgressState& s, double rate, double eta_s);

private:
  bool quiet_, tty_;
  double interval_s_;
  std::FILE* out_;
  using Clock = std::chrono::steady_clock;
  Clock::time_point last_, start_;
  std::uint64_t last_ps_ = 0;
  double last_time_ = 0, rate_ = 0, sim_rate_ = 0;
  bool printed_ = false, first_ = true;
};

} // namespace chute::dem
