// Progress line (see chute/dem/run_progress.hpp), and its interval from the run's scene.
#include "chute/dem/run_progress.hpp"

#include <unistd.h>

#include <cmath>
#include <iomanip>
#include <sstream>
#include <toml++/toml.h>

#include "run_driver.hpp"

namespace chute::dem {

Progress::Progress(bool quiet, double interval_s, std::FILE* out)
    : quiet_(quiet), tty_(!quiet && isatty(fileno(out)) == 1), interval_s_(interval_s), out_(out),
      last_(Clock::now()), start_(last_) {}

std::string Progress::line(const ProgressState& s, double rate, double eta_s) {
  std::ostringstream os;
  os.setf(std::ios::fixed);
  os.precision(2);
  const double pct = s.target > 0 ? 100.0 * s.time / s.target : 0.0;
  os << "t = " << s.time << " / " << s.target << " (" << std::setprecision(1) << pct << " %)";
  os.unsetf(std::ios::fixed);
  os.precision(3);
  os << ", " << rate << " particle-steps/s, ETA ";
  if (std::isfinite(eta_s) && eta_s >= 0) {
    const long long e = std::llround(eta_s);
    if (s.time >= s.target)
      os << "0s";
    else if (e >= 3600)
      os << e / 3600 << "h" << (e % 3600) / 60 << "m";
    else if (e >= 60)
      os << e / 60 << "m" << e % 60 << "s";
    else
      os << e << "s";
  } else {
    os << "?";
  }
  os.precision(4);
  os << ", V_L = " << s.v_l << ", steady " << (s.steady ? "yes" : "no")
     << (s.averaging ? " (averaging)" : "");
  return os.str();
}

void Progress::update(const ProgressState& s, bool force) {
  if (quiet_) return;
  const auto now = Clock::now();
  const double since = std::chrono::duration<double>(now - last_).count();
  const double due = tty_ ? 0.5 : interval_s_;
  if (!force && since < due) return;
  if (since > 0 && !first_) {
    rate_ = double(s.particle_steps - last_ps_) / since;
    sim_rate_ = (s.time - last_time_) / since;
  } else if (first_) {
    const double total = std::chrono::duration<double>(now - start_).count();
    rate_ = total > 0 ? double(s.particle_steps) / total : 0.0;
  }
  first_ = false;
  last_ = now;
  last_ps_ = s.particle_steps;
  last_time_ = s.time;
  const double eta = s.time >= s.target ? 0.0
                     : sim_rate_ > 0    ? (s.target - s.time) / sim_rate_
                                        : NAN;
  const std::string l = line(s, rate_, eta);
  if (tty_)
    std::fprintf(out_, "\r%-110s", l.c_str());
  else
    std::fprintf(out_, "%s\n", l.c_str());
  std::fflush(out_);
  printed_ = true;
}

void Progress::finish() {
  if (tty_ && printed_) std::fprintf(out_, "\n");
  printed_ = false;
}

namespace driver {

double progress_interval_from(const Scene& s) {
  try {
    auto t = toml::parse(s.toml_text);
    if (auto v = t.at_path("run.progress_interval").value<double>()) return *v;
  } catch (const toml::parse_error&) {
  }
  return 30.0;
}

} // namespace driver
} // namespace chute::dem
