// Skewness S of the depth-integrated transverse profile phi(y) (paper, sec. 5).
#include "chute/dem/diagnostics/skewness.hpp"

#include <cmath>
#include <limits>

namespace chute::dem::diag {

double skewness(const std::vector<double>& y, const std::vector<double>& phi) {
  double m0 = 0, m1 = 0;
  for (std::size_t j = 0; j < y.size(); ++j) {
    m0 += phi[j];
    m1 += phi[j] * y[j];
  }
  if (!(m0 > 0)) return std::numeric_limits<double>::quiet_NaN();
  const double mu = m1 / m0;
  double m2 = 0, m3 = 0;
  for (std::size_t j = 0; j < y.size(); ++j) {
    const double d = y[j] - mu;
    m2 += phi[j] * d * d;
    m3 += phi[j] * d * d * d;
  }
  m2 /= m0;
  m3 /= m0;
  if (!(m2 > 0)) return std::numeric_limits<double>::quiet_NaN();
  return m3 / std::pow(m2, 1.5);
}

} // namespace chute::dem::diag
