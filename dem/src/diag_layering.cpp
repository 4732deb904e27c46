// Layering index I_L (see layering.hpp for our reading of the paper's definition).
#include "chute/dem/diagnostics/layering.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace chute::dem::diag {

Layering layering_index(const std::vector<double>& z, const std::vector<double>& phi_z,
                        double dz, double threshold) {
  Layering out;
  double total = 0;
  for (double v : phi_z)
    if (std::isfinite(v)) total += v * dz;
  if (!(total > 0)) {
    out.index = std::numeric_limits<double>::quiet_NaN();
    return out;
  }
  // z_95: top edge of the cell where the cumulative volume passes 95 %.
  double cum = 0;
  out.z95 = z.empty() ? 0 : z.back() + 0.5 * dz;
  for (std::size_t k = 0; k < phi_z.size(); ++k) {
    if (std::isfinite(phi_z[k])) cum += phi_z[k] * dz;
    if (cum >= 0.95 * total) {
      out.z95 = z[k] + 0.5 * dz;
      break;
    }
  }
  int layered = 0;
  for (int i = 1; (i + 1) <= out.z95 + 1e-9; ++i) {
    double sum = 0, mn = std::numeric_limits<double>::infinity();
    int cnt = 0;
    for (std::size_t k = 0; k < z.size(); ++k)
      if (z[k] >= i && z[k] < i + 1 && std::isfinite(phi_z[k])) {
        sum += phi_z[k];
        mn = std::min(mn, phi_z[k]);
        ++cnt;
      }
    if (cnt == 0) continue;
    ++out.layers;
    if (sum / cnt - mn - threshold > 0) ++layered;
  }
  out.index = out.layers > 0 ? static_cast<double>(layered) / out.layers
                             : std::numeric_limits<double>::quiet_NaN();
  return out;
}

} // namespace chute::dem::diag
