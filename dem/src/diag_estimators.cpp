// Error estimates of the run's scalars (see estimators.hpp).
#include "chute/dem/diagnostics/estimators.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "chute/dem/statistics.hpp"

namespace chute::dem::diag {

namespace {
runfile::Scalar to_scalar(const MeanError& m) { return {m.mean, m.stderr_}; }
} // namespace

runfile::Scalar mean_of(const std::vector<double>& x) { return to_scalar(block_average(x)); }

runfile::Scalar ratio_of(const std::vector<double>& a, const std::vector<double>& b) {
  return to_scalar(ratio_average(a, b));
}

runfile::Scalar function_of_means(const std::vector<const std::vector<double>*>& series,
                                  const std::function<double(const std::vector<double>&)>& g) {
  runfile::Scalar out;
  if (series.empty() || series[0]->empty()) return out;
  const std::size_t n = series[0]->size(), q = series.size();
  std::vector<double> m(q, 0.0), sd(q, 0.0);
  for (std::size_t a = 0; a < q; ++a) {
    for (double v : *series[a]) m[a] += v;
    m[a] /= static_cast<double>(n);
    for (double v : *series[a]) sd[a] += (v - m[a]) * (v - m[a]);
    sd[a] = std::sqrt(sd[a] / std::max<std::size_t>(1, n - 1));
  }
  out.value = g(m);
  std::vector<double> grad(q, 0.0);
  for (std::size_t a = 0; a < q; ++a) {
    const double h = 1e-6 * std::max({std::abs(m[a]), sd[a], 1e-12});
    auto mp = m, mm = m;
    mp[a] += h;
    mm[a] -= h;
    grad[a] = (g(mp) - g(mm)) / (2 * h);
  }
  std::vector<double> lin(n, 0.0);
  for (std::size_t k = 0; k < n; ++k)
    for (std::size_t a = 0; a < q; ++a) lin[k] += grad[a] * ((*series[a])[k] - m[a]);
  out.stderr_ = block_average(lin).stderr_;
  return out;
}

runfile::Scalar std_of(const std::vector<double>& x) {
  runfile::Scalar out;
  if (x.size() < 2) return out;
  double m = 0;
  for (double v : x) m += v;
  m /= static_cast<double>(x.size());
  std::vector<double> d2(x.size());
  double var = 0;
  for (std::size_t k = 0; k < x.size(); ++k) {
    d2[k] = (x[k] - m) * (x[k] - m);
    var += d2[k];
  }
  var /= static_cast<double>(x.size() - 1);
  out.value = std::sqrt(var);
  const double se_var = block_average(d2).stderr_;
  out.stderr_ = out.value > 0 ? se_var / (2 * out.value) : 0.0;
  return out;
}

void add_sums(Sums& a, const Sums& b, double s) {
  for (const auto& [k, v] : b) {
    auto& t = a[k];
    if (t.size() < v.size()) t.resize(v.size(), 0.0);
    for (std::size_t i = 0; i < v.size(); ++i) t[i] += s * v[i];
  }
}

void round_to_float(Sums& s) {
  constexpr double kMax = std::numeric_limits<float>::max();
  for (auto& [k, v] : s)
    for (double& x : v)
      if (std::abs(x) <= kMax) x = static_cast<double>(static_cast<float>(x));
}

runfile::Scalar jackknife(const Sums& total, std::size_t samples, const std::vector<Block>& blocks,
                          const std::function<double(const Sums&, std::size_t)>& est) {
  runfile::Scalar out;
  out.value = est(total, samples);
  std::vector<double> loo;
  for (const Block& b : blocks) {
    if (b.samples == 0 || b.samples >= samples) continue;
    Sums s;
    for (const auto& [k, v] : b.sums) {
      auto it = total.find(k);
      if (it == total.end()) continue;
      auto& t = s[k];
      t = it->second;
      for (std::size_t i = 0; i < v.size() && i < t.size(); ++i) t[i] -= v[i];
    }
    const double e = est(s, samples - b.samples);
    if (std::isfinite(e)) loo.push_back(e);
  }
  if (loo.size() < 2) return out;
  double m = 0;
  for (double v : loo) m += v;
  m /= static_cast<double>(loo.size());
  double var = 0;
  for (double v : loo) var += (v - m) * (v - m);
  const double B = static_cast<double>(loo.size());
  out.stderr_ = std::sqrt((B - 1) / B * var);
  return out;
}

} // namespace chute::dem::diag
