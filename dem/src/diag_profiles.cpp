// Profiles of phi, v_x and T across the depth and the width (see profiles.hpp).
#include "chute/dem/diagnostics/profiles.hpp"

#include <cmath>
#include <limits>

#include "chute/dem/units.hpp"

namespace chute::dem::diag {

void add_slab_volumes(const Grid& g, const Particles& p, double* vol_z, double* vol_y) {
  std::vector<Weight> w;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double r = p.r[i], vol = kPi / 6.0 * 8.0 * r * r * r;
    if (vol_z) {
      w.clear();
      sphere_slab_weights(g.z, p.x[i].z, r, w);
      for (const Weight& q : w) vol_z[q.index] += q.w * vol;
    }
    if (vol_y) {
      w.clear();
      sphere_slab_weights(g.y, p.x[i].y, r, w);
      for (const Weight& q : w) vol_y[q.index] += q.w * vol;
    }
  }
}

std::vector<double> phi_z_from_volumes(const Grid& g, const std::vector<double>& vol_z,
                                       std::size_t samples) {
  std::vector<double> out(g.z.n, std::numeric_limits<double>::quiet_NaN());
  if (samples == 0 || vol_z.size() != g.z.n) return out;
  const double norm = 1.0 / (static_cast<double>(samples) * g.length * g.width * g.z.h);
  for (std::size_t k = 0; k < g.z.n; ++k) out[k] = vol_z[k] * norm;
  return out;
}

Profiles make_profiles(const Grid& g, const CrossSection& f, const std::vector<double>& vol_z,
                       const std::vector<double>& vol_y, std::size_t samples) {
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  Profiles p;
  const std::size_t ny = g.y.n, nz = g.z.n;
  for (std::size_t j = 0; j < ny; ++j) p.y.push_back(g.y.centre(j));
  for (std::size_t k = 0; k < nz; ++k) p.z.push_back(g.z.centre(k));
  p.phi_z = phi_z_from_volumes(g, vol_z, samples);
  p.phi_y.assign(ny, kNaN);
  if (samples > 0 && vol_y.size() == ny) {
    const double norm = 1.0 / (static_cast<double>(samples) * g.length * g.y.h);
    for (std::size_t j = 0; j < ny; ++j) p.phi_y[j] = vol_y[j] * norm;
  }
  p.vx_z.assign(nz, kNaN);
  p.T_z.assign(nz, kNaN);
  p.vx_y.assign(ny, kNaN);
  p.T_y.assign(ny, kNaN);
  if (f.rho.size() != g.cells()) return p;
  std::vector<double> rz(nz, 0), jz(nz, 0), tz(nz, 0), rtz(nz, 0);
  std::vector<double> ry(ny, 0), jy(ny, 0), ty(ny, 0), rty(ny, 0);
  for (std::size_t k = 0; k < nz; ++k)
    for (std::size_t j = 0; j < ny; ++j) {
      const std::size_t c = g.cell(j, k);
      const double rho = f.rho[c];
      if (!(rho > 0)) continue;
      rz[k] += rho;
      ry[j] += rho;
      jz[k] += rho * f.vx[c];
      jy[j] += rho * f.vx[c];
      if (std::isfinite(f.Ttr[c])) {
        tz[k] += rho * f.Ttr[c];
        ty[j] += rho * f.Ttr[c];
        rtz[k] += rho;
        rty[j] += rho;
      }
    }
  for (std::size_t k = 0; k < nz; ++k) {
    if (rz[k] > 0) p.vx_z[k] = jz[k] / rz[k];
    if (rtz[k] > 0) p.T_z[k] = tz[k] / rtz[k];
  }
  for (std::size_t j = 0; j < ny; ++j) {
    if (ry[j] > 0) p.vx_y[j] = jy[j] / ry[j];
    if (rty[j] > 0) p.T_y[j] = ty[j] / rty[j];
  }
  return p;
}

} // namespace chute::dem::diag
