// Widening the coarse graining of stored fields (rheology.hpp, widen_coarse_graining): a field
// coarse-grained with a Gaussian of width w, convolved with another of width s, is the field
// coarse-grained with width sqrt(w^2 + s^2) (Gaussians compose). That holds for the densities,
// which are linear in the kernel; velocity and stress are recovered from them.
#include <cmath>
#include <string>

#include "chute/calibration/rheology.hpp"
#include "chute/common/error.hpp"

namespace chute::calibration {
namespace {

// The cell-integrated Gaussian of standard deviation s on a grid of spacing h, truncated at 3 s.
std::vector<double> weights(double s, double h) {
  const int half = static_cast<int>(std::ceil(3.0 * s / h));
  std::vector<double> w(2 * half + 1);
  double sum = 0;
  for (int k = -half; k <= half; ++k) {
    const double a = (k - 0.5) * h / (std::sqrt(2.0) * s), b = (k + 0.5) * h / (std::sqrt(2.0) * s);
    sum += w[k + half] = 0.5 * (std::erf(b) - std::erf(a));
  }
  for (double& x : w) x /= sum;
  return w;
}

// In place, row-major [z][y]: along y (periodic or zero outside), then along z (zero outside:
// no grains below the base or above the grid).
void convolve(std::vector<double>& m, std::size_t ny, std::size_t nz, const std::vector<double>& wy,
              const std::vector<double>& wz, bool periodic_y) {
  std::vector<double> tmp(m.size(), 0.0);
  const long hy = static_cast<long>(wy.size() / 2), hz = static_cast<long>(wz.size() / 2);
  for (std::size_t k = 0; k < nz; ++k)
    for (long j = 0; j < static_cast<long>(ny); ++j) {
      double s = 0;
      for (long d = -hy; d <= hy; ++d) {
        long jj = j + d;
        if (periodic_y) jj = ((jj % long(ny)) + long(ny)) % long(ny);
        else if (jj < 0 || jj >= long(ny)) continue;
        s += wy[d + hy] * m[k * ny + jj];
      }
      tmp[k * ny + j] = s;
    }
  for (long k = 0; k < static_cast<long>(nz); ++k)
    for (std::size_t j = 0; j < ny; ++j) {
      double s = 0;
      for (long d = -hz; d <= hz; ++d) {
        const long kk = k + d;
        if (kk >= 0 && kk < long(nz)) s += wz[d + hz] * tmp[kk * ny + j];
      }
      m[k * ny + j] = s;
    }
}

} // namespace

runfile::CrossSectionFields widen_coarse_graining(const runfile::CrossSectionFields& f,
                                                  double s, double rho_s) {
  if (!(s > 0.0 && s < 0.25 * std::max(f.width, f.dz * double(f.n_z))))
    throw InputError("--smooth " + std::to_string(s) + " for '" + f.path +
                     "': the added width must be > 0 and below a quarter of the cross-section");
  const std::size_t n = f.n_y * f.n_z;
  const auto wy = weights(s, f.dy), wz = weights(s, f.dz);
  const char* v_names[3] = {"vx", "vy", "vz"};
  const std::vector<double>& phi = f.map("phi");
  // The densities: phi, the momentum phi v (per rho_s), and the momentum flux
  // sigma_ab + rho v_a v_b (compression positive, the kinetic part included).
  std::vector<double> phis = phi;
  std::vector<std::vector<double>> mom(3, std::vector<double>(n, 0.0));
  for (int a = 0; a < 3; ++a) {
    const auto& v = f.map(v_names[a]);
    for (std::size_t c = 0; c < n; ++c)
      if (phi[c] > 0.0 && std::isfinite(v[c])) mom[a][c] = phi[c] * v[c];
  }
  runfile::CrossSectionFields out = f;
  out.maps.clear();
  auto index = [](char x) { return x == 'x' ? 0 : x == 'y' ? 1 : 2; };
  for (const auto& [name, m] : f.maps) {
    if (name.rfind("stress_", 0) != 0 || name.size() != 9) continue; // stress_ab
    const int a = index(name[7]), b = index(name[8]);
    std::vector<double> flux(n, 0.0);
    for (std::size_t c = 0; c < n; ++c) {
      const double pv = phi[c] > 0.0 ? mom[a][c] * mom[b][c] / phi[c] : 0.0;
      flux[c] = (std::isfinite(m[c]) ? m[c] : 0.0) + rho_s * pv;
    }
    convolve(flux, f.n_y, f.n_z, wy, wz, f.periodic_y);
    out.maps[name] = std::move(flux); // momentum flux for now; made a stress below
  }
  convolve(phis, f.n_y, f.n_z, wy, wz, f.periodic_y);
  for (auto& m : mom) convolve(m, f.n_y, f.n_z, wy, wz, f.periodic_y);
  for (int a = 0; a < 3; ++a) {
    std::vector<double> v(n, std::numeric_limits<double>::quiet_NaN());
    for (std::size_t c = 0; c < n; ++c)
      if (phis[c] > 1e-12) v[c] = mom[a][c] / phis[c];
    out.maps[v_names[a]] = std::move(v);
  }
  for (auto& [name, m] : out.maps) {
    if (name.rfind("stress_", 0) != 0) continue;
    const int a = index(name[7]), b = index(name[8]);
    for (std::size_t c = 0; c < n; ++c)
      if (phis[c] > 1e-12) m[c] -= rho_s * mom[a][c] * mom[b][c] / phis[c];
  }
  out.maps["phi"] = std::move(phis);
  out.cg_width = f.cg_width >= 0.0 ? std::sqrt(f.cg_width * f.cg_width + s * s) : -1.0;
  out.kernel = "gaussian";
  return out;
}

} // namespace chute::calibration
