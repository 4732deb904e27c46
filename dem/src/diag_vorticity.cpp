// Vorticity of the averaged cross-section flow and the rolls (see vorticity.hpp).
#include "chute/dem/diagnostics/vorticity.hpp"

#include <algorithm>
#include <cmath>

namespace chute::dem::diag {

RollAnalysis analyse_rolls(const Grid& g, const std::vector<double>& rho,
                           const std::vector<double>& jy, const std::vector<double>& jz,
                           const std::vector<double>& phi) {
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  constexpr double kWallMargin = 1.5, kBaseMargin = 1.5, kPhiMin = 0.02;
  RollAnalysis r;
  const long ny = static_cast<long>(g.y.n), nz = static_cast<long>(g.z.n);
  const std::size_t n = g.cells();
  const auto rs = box_smooth(g, rho), ys = box_smooth(g, jy), zs = box_smooth(g, jz);
  const auto ps = box_smooth(g, phi);
  std::vector<double> vy(n, kNaN), vz(n, kNaN);
  for (std::size_t c = 0; c < n; ++c)
    if (rs[c] > 0) {
      vy[c] = ys[c] / rs[c];
      vz[c] = zs[c] / rs[c];
    }
  const int oy = std::max(1, smoothing_half_width(g.y.h)),
            oz = std::max(1, smoothing_half_width(g.z.h));
  r.vorticity.assign(n, kNaN);
  double vmax = kNaN;
  for (long k = 0; k < nz; ++k)
    for (long j = 0; j < ny; ++j) {
      long jm = j - oy, jp = j + oy;
      if (g.periodic_y) {
        jm = ((jm % ny) + ny) % ny;
        jp = jp % ny;
      } else if (jm < 0 || jp >= ny) {
        continue;
      }
      if (k - oz < 0 || k + oz >= nz) continue;
      const double dvz_dy = (vz[k * ny + jp] - vz[k * ny + jm]) / (2.0 * oy * g.y.h);
      const double dvy_dz = (vy[(k + oz) * ny + j] - vy[(k - oz) * ny + j]) / (2.0 * oz * g.z.h);
      const double w = dvz_dy - dvy_dz;
      const std::size_t c = static_cast<std::size_t>(k * ny + j);
      r.vorticity[c] = w;
      const double y = g.y.centre(j), z = g.z.centre(k);
      const bool inside = z >= kBaseMargin &&
                          (g.periodic_y || (y >= kWallMargin && y <= g.width - kWallMargin)) &&
                          ps[c] >= kPhiMin && std::isfinite(w);
      if (inside && !(std::abs(w) <= vmax)) vmax = std::abs(w);
    }
  r.max_vorticity = vmax;
  // Stream function of the (unsmoothed) mean in-plane mass flux.
  r.streamfunction.assign(n, 0.0);
  for (long j = 0; j < ny; ++j) {
    double s = 0;
    for (long k = 0; k < nz; ++k) {
      s += jy[k * ny + j] * g.z.h;
      r.streamfunction[k * ny + j] = s;
    }
  }
  locate_rolls(g, r);
  return r;
}

void locate_rolls(const Grid& g, RollAnalysis& r) {
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  const long ny = static_cast<long>(g.y.n), nz = static_cast<long>(g.z.n);
  r.roll_strength = 0;
  r.roll_sense = 0;
  r.roll_centre_distance = kNaN;
  if (g.periodic_y || r.streamfunction.size() != g.cells()) return;
  double best[2] = {0, 0}, at[2] = {kNaN, kNaN};
  for (long k = 0; k < nz; ++k) {
    if (g.z.centre(k) < 1.0) continue;
    for (long j = 0; j < ny; ++j) {
      const int half = g.y.centre(j) < 0.5 * g.width ? 0 : 1;
      const double p = r.streamfunction[k * ny + j];
      if (std::abs(p) > std::abs(best[half])) {
        best[half] = p;
        at[half] = half == 0 ? g.y.centre(j) : g.width - g.y.centre(j);
      }
    }
  }
  r.roll_strength = std::max(std::abs(best[0]), std::abs(best[1]));
  if (best[0] < 0 && best[1] > 0)
    r.roll_sense = -1;
  else if (best[0] > 0 && best[1] < 0)
    r.roll_sense = +1;
  if (std::isfinite(at[0]) && std::isfinite(at[1])) r.roll_centre_distance = 0.5 * (at[0] + at[1]);
}

} // namespace chute::dem::diag
