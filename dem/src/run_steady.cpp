// Steady-state detector (criterion documented in chute/dem/run_steady.hpp).
#include "chute/dem/run_steady.hpp"

#include <algorithm>
#include <cmath>

#include "chute/dem/statistics.hpp"

namespace chute::dem {

DriftResult drift_test(const std::vector<double>& t, const std::vector<double>& y,
                       const SteadyCriterion& c, double floor) {
  DriftResult r;
  const std::size_t n = std::min(t.size(), y.size());
  if (n < 2) return r;
  const double t_end = t[n - 1];
  // The window must be covered: a run younger than W is never steady.
  if (t_end - t[0] < c.window * (1.0 - 1e-9)) return r;
  const double t0 = t_end - c.window;
  const auto first = static_cast<std::size_t>(
      std::lower_bound(t.begin(), t.begin() + static_cast<std::ptrdiff_t>(n),
                       t0 - 1e-9 * c.window) -
      t.begin());
  const std::size_t m = n - first;
  r.samples = m;
  if (m < std::max<std::size_t>(c.min_samples, 4)) return r;
  const std::size_t half = m / 2;
  std::vector<double> early(y.begin() + static_cast<std::ptrdiff_t>(first),
                            y.begin() + static_cast<std::ptrdiff_t>(first + half));
  std::vector<double> late(y.begin() + static_cast<std::ptrdiff_t>(n - half),
                           y.begin() + static_cast<std::ptrdiff_t>(n));
  std::vector<double> all(y.begin() + static_cast<std::ptrdiff_t>(first),
                          y.begin() + static_cast<std::ptrdiff_t>(n));
  const MeanError a = block_average(std::move(early)), b = block_average(std::move(late));
  const MeanError w = block_average(std::move(all));
  if (!std::isfinite(a.mean) || !std::isfinite(b.mean)) return r;
  r.mean = w.mean;
  r.drift = std::abs(b.mean - a.mean);
  const double sa = std::isfinite(a.stderr_) ? a.stderr_ : 0.0;
  const double sb = std::isfinite(b.stderr_) ? b.stderr_ : 0.0;
  r.noise = std::sqrt(sa * sa + sb * sb);
  r.scale = std::max(std::abs(w.mean), floor);
  r.steady = r.drift + c.confidence * r.noise <= c.tolerance * r.scale;
  return r;
}

SteadyVerdict steady_test(const std::vector<double>& t, const std::vector<double>& v_l,
                          const std::vector<double>& e_k, const SteadyCriterion& c) {
  SteadyVerdict v;
  v.velocity = drift_test(t, v_l, c, 1e-3);
  v.energy = drift_test(t, e_k, c, 1e-6);
  v.steady = v.velocity.steady && v.energy.steady;
  return v;
}

bool window_drifts(const std::vector<double>& t, const std::vector<double>& v,
                   const SteadyCriterion& c) {
  const std::size_t n = std::min(t.size(), v.size());
  if (n < std::max<std::size_t>(c.min_samples, 4)) return false;
  SteadyCriterion whole = c;
  whole.window = t[n - 1] - t[0];
  const DriftResult d = drift_test(t, v, whole, 1e-3);
  return d.samples > 0 && d.drift > c.tolerance * d.scale && d.drift > c.confidence * d.noise;
}

} // namespace chute::dem
