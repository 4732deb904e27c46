// Cell-level tensors of the local rheology (chute/calibration/rheology.hpp): the strain rate of
// the x-averaged velocity, the symmetric stress, their invariants and the misalignment of
// their principal axes.
#include <Eigen/Dense>

#include <cmath>
#include <limits>

#include "chute/calibration/rheology.hpp"

namespace chute::calibration {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

Eigen::Matrix3d matrix(const Sym3& t) {
  Eigen::Matrix3d m;
  m << t[0], t[1], t[2], t[1], t[3], t[4], t[2], t[4], t[5];
  return m;
}

/// A':A' of the deviator of a symmetric tensor.
double deviator_square(const Sym3& t) {
  const double m = (t[0] + t[3] + t[5]) / 3.0;
  const double a = t[0] - m, b = t[3] - m, c = t[5] - m;
  return a * a + b * b + c * c + 2.0 * (t[1] * t[1] + t[2] * t[2] + t[4] * t[4]);
}

/// Unit eigenvector of the deviator's largest (`largest`) or smallest eigenvalue, or a zero
/// vector when that eigenvalue is repeated (the axis is then any direction of a plane). The
/// relative gap 1e-9 is far below any measured anisotropy and far above round-off.
Eigen::Vector3d major_axis(const Sym3& t, bool largest) {
  Eigen::Matrix3d m = matrix(t);
  m -= (m.trace() / 3.0) * Eigen::Matrix3d::Identity();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(m);
  if (es.info() != Eigen::Success) return Eigen::Vector3d::Zero();
  const Eigen::Vector3d ev = es.eigenvalues(); // ascending
  const double spread = ev[2] - ev[0];
  const double gap = largest ? ev[2] - ev[1] : ev[1] - ev[0];
  if (!(spread > 0.0) || !(gap > 1e-9 * spread)) return Eigen::Vector3d::Zero();
  return es.eigenvectors().col(largest ? 2 : 0);
}

/// d/dy or d/dz of map m at cell (k, j): central, else one-sided towards the finite neighbour.
double derivative(const std::vector<double>& m, const runfile::CrossSectionFields& f, std::size_t k,
                  std::size_t j, bool along_y) {
  const double centre = m[k * f.n_y + j];
  if (!std::isfinite(centre)) return kNaN;
  const long n = static_cast<long>(along_y ? f.n_y : f.n_z);
  const long i = static_cast<long>(along_y ? j : k);
  const double h = along_y ? f.dy : f.dz;
  auto value = [&](long q) {
    if (along_y && f.periodic_y) q = ((q % n) + n) % n;
    if (q < 0 || q >= n) return kNaN;
    const std::size_t c =
        along_y ? k * f.n_y + static_cast<std::size_t>(q) : static_cast<std::size_t>(q) * f.n_y + j;
    return m[c];
  };
  const double lo = value(i - 1), hi = value(i + 1);
  if (std::isfinite(lo) && std::isfinite(hi)) return (hi - lo) / (2.0 * h);
  if (std::isfinite(hi)) return (hi - centre) / h;
  if (std::isfinite(lo)) return (centre - lo) / h;
  return kNaN;
}

} // namespace

double misalignment_deg(const Sym3& stress, const Sym3& strain_rate) {
  // Compression positive: the major compressive stress is the largest eigenvalue of sigma';
  // the flow compresses fastest along the smallest eigenvalue of D'. Axes have no sign.
  const Eigen::Vector3d a = major_axis(stress, true), b = major_axis(strain_rate, false);
  if (a.squaredNorm() == 0.0 || b.squaredNorm() == 0.0) return kNaN;
  // atan2 of the sine and the cosine: acos loses half the digits near 0.
  return std::atan2(a.cross(b).norm(), std::abs(a.dot(b))) * 180.0 / std::numbers::pi;
}

CellInvariants cell_invariants(const Sym3& s, const Sym3& d, double grain_diameter, double rho_s) {
  CellInvariants c;
  c.p = (s[0] + s[3] + s[5]) / 3.0;
  c.tau = std::sqrt(0.5 * deviator_square(s));
  c.shear_rate = std::sqrt(2.0 * deviator_square(d));
  const bool pressed = c.p > 0.0 && std::isfinite(c.p);
  c.mu = pressed ? c.tau / c.p : kNaN;
  c.inertial = pressed ? c.shear_rate * grain_diameter / std::sqrt(c.p / rho_s) : kNaN;
  c.misalignment_deg = misalignment_deg(s, d);
  return c;
}

std::vector<Sym3> strain_rate_field(const runfile::CrossSectionFields& f) {
  const auto &vx = f.map("vx"), &vy = f.map("vy"), &vz = f.map("vz");
  std::vector<Sym3> out(f.n_y * f.n_z);
  for (std::size_t k = 0; k < f.n_z; ++k)
    for (std::size_t j = 0; j < f.n_y; ++j) {
      const double vx_y = derivative(vx, f, k, j, true), vx_z = derivative(vx, f, k, j, false);
      const double vy_y = derivative(vy, f, k, j, true), vy_z = derivative(vy, f, k, j, false);
      const double vz_y = derivative(vz, f, k, j, true), vz_z = derivative(vz, f, k, j, false);
      out[k * f.n_y + j] = {0.0, 0.5 * vx_y, 0.5 * vx_z, vy_y, 0.5 * (vy_z + vz_y), vz_z};
    }
  return out;
}

const std::vector<std::string>& rheology_required_maps() {
  static const std::vector<std::string> names = {"phi",       "vx",        "vy",        "vz",
                                                 "stress_xx", "stress_yy", "stress_zz", "stress_xy",
                                                 "stress_xz", "stress_yz"};
  return names;
}

const std::vector<std::string>& rheology_optional_maps() {
  static const std::vector<std::string> names = {"stress_yx", "stress_zx", "stress_zy"};
  return names;
}

std::vector<Sym3> stress_field(const runfile::CrossSectionFields& f) {
  const auto &xx = f.map("stress_xx"), &yy = f.map("stress_yy"), &zz = f.map("stress_zz");
  const auto &xy = f.map("stress_xy"), &xz = f.map("stress_xz"), &yz = f.map("stress_yz");
  // A transpose that is absent is taken equal (a file written with the symmetric part only).
  const auto& yx = f.has("stress_yx") ? f.map("stress_yx") : xy;
  const auto& zx = f.has("stress_zx") ? f.map("stress_zx") : xz;
  const auto& zy = f.has("stress_zy") ? f.map("stress_zy") : yz;
  std::vector<Sym3> out(f.n_y * f.n_z);
  for (std::size_t c = 0; c < out.size(); ++c)
    out[c] = {xx[c], 0.5 * (xy[c] + yx[c]), 0.5 * (xz[c] + zx[c]),
              yy[c], 0.5 * (yz[c] + zy[c]), zz[c]};
  return out;
}

} // namespace chute::calibration
