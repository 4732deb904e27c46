// Regime classification from the measured order parameters (see regime.hpp).
#include "chute/dem/diagnostics/regime.hpp"

#include <algorithm>
#include <cmath>

namespace chute::dem::diag {

Core find_core(const Grid& g, const std::vector<double>& ps) {
  Core c;
  std::size_t best = 0;
  for (std::size_t i = 0; i < ps.size(); ++i)
    if (ps[i] > ps[best]) best = i;
  if (ps.empty()) return c;
  const std::size_t jy = best % g.y.n, kz = best / g.y.n;
  c.phi_max = ps[best];
  c.y = g.y.centre(jy);
  c.z = g.z.centre(kz);
  const std::size_t k0 = std::min(g.z.n - 1, static_cast<std::size_t>(std::floor(0.5 / g.z.h)));
  c.phi_base = ps[g.cell(jy, k0)];
  return c;
}

std::string classify_regime(const RegimeInputs& in, const RegimeCriteria& k) {
  if (!in.steady) return "not steady";
  if (std::abs(in.v_l) < k.arrest_velocity) return "arrested"; // false for NaN
  const Core& c = in.core;
  const bool supported = c.phi_max >= k.supported_phi_max && c.z >= k.supported_core_height &&
                         c.phi_base <= k.supported_base_ratio * c.phi_max;
  if (supported) {
    const bool asym =
        (std::isfinite(in.skewness_std) && in.skewness_std >= k.asymmetric_skewness) ||
        (std::isfinite(in.skewness_mean) && std::abs(in.skewness_mean) >= k.asymmetric_skewness);
    return asym ? "AC" : "C";
  }
  if (!(in.max_vorticity >= k.roll_vorticity)) return "U";
  if (in.layering_index >= k.side_roll_layering && std::isfinite(in.roll_centre_distance) &&
      in.roll_centre_distance < k.side_roll_fraction * in.width)
    return "SR";
  return in.roll_sense > 0 ? "R+" : "R-";
}

} // namespace chute::dem::diag
