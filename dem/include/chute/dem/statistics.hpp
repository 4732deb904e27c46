#pragma once
// Standard errors of time averages of correlated series by block averaging (Flyvbjerg &
// Petersen, J. Chem. Phys. 91, 461 (1989)): the series is halved by pairwise averaging until
// the error estimate reaches its plateau; the largest estimate with at least 4 blocks is taken
// (conservative when the plateau is not reached).
#include <cmath>
#include <limits>
#include <vector>

namespace chute::dem {

struct MeanError {
  double mean = std::numeric_limits<double>::quiet_NaN();
  double stderr_ = std::numeric_limits<double>::quiet_NaN();
  std::size_t samples = 0;
};

inline MeanError block_average(std::vector<double> x) {
  MeanError out;
  out.samples = x.size();
  if (x.empty()) return out;
  double s = 0;
  for (double v : x) s += v;
  out.mean = s / x.size();
  if (x.size() < 2) return out;
  double best = 0;
  while (x.size() >= 4) {
    const std::size_t n = x.size();
    double var = 0;
    for (double v : x) var += (v - out.mean) * (v - out.mean);
    var /= (n - 1);
    best = std::max(best, std::sqrt(var / n));
    std::vector<double> half(n / 2);
    for (std::size_t i = 0; i < n / 2; ++i) half[i] = 0.5 * (x[2 * i] + x[2 * i + 1]);
    x.swap(half);
  }
  if (best == 0 && x.size() >= 2) { // fewer than 4 samples: plain standard error
    double var = 0;
    for (double v : x) var += (v - out.mean) * (v - out.mean);
    best = std::sqrt(var / (x.size() - 1) / x.size());
  }
  out.stderr_ = best;
  return out;
}

/// Ratio estimate <a>/<b> with its standard error by block-averaging the linearised series
/// a - r b (delta method), e.g. mu_b = <F_x>/<F_z>.
inline MeanError ratio_average(const std::vector<double>& a, const std::vector<double>& b) {
  MeanError ma = block_average(a), mb = block_average(b);
  MeanError out;
  out.samples = a.size();
  if (a.empty() || mb.mean == 0) return out;
  out.mean = ma.mean / mb.mean;
  std::vector<double> lin(a.size());
  for (std::size_t i = 0; i < a.size(); ++i) lin[i] = (a[i] - out.mean * b[i]) / mb.mean;
  out.stderr_ = block_average(lin).stderr_;
  return out;
}

} // namespace chute::dem
