// Transverse viscosity of the transverse model (docs/calibration.md, "Transverse viscosity"):
// eta = H D (a sqrt(g H cos theta) + b |u|), fitted to the DEM's depth-averaged profiles through
// the model's own steady balance.
#include <cmath>
#include <numbers>

#include "chute/calibration/fits.hpp"
#include "chute/common/error.hpp"

namespace chute::calibration {

double TransverseViscosityPoint::dense_factor() const noexcept {
  return holdup * std::sqrt(holdup * std::cos(theta));
}
double TransverseViscosityPoint::kinetic_factor() const noexcept {
  return holdup * std::abs(u);
}

std::vector<TransverseViscosityPoint>
transverse_viscosity_points(const std::vector<runfile::RunSummary>& runs,
                            const laws::WallFriction& basal_friction,
                            const laws::BoundaryVelocity& basal_velocity,
                            std::vector<SkippedInput>& skipped) {
  std::vector<TransverseViscosityPoint> out;
  for (const auto& r : runs) {
    auto skip = [&](const std::string& why) { skipped.push_back({r.path, "transverse viscosity: " + why}); };
    const auto iy = r.profiles.find("y"), iu = r.profiles.find("vx_y");
    if (!(std::isfinite(r.width) && r.width > 0.0)) {
      skip("no side walls");
      continue;
    }
    if (iy == r.profiles.end() || iu == r.profiles.end() || iy->second.size() < 8 ||
        iy->second.size() != iu->second.size()) {
      skip("no profile y, vx_y");
      continue;
    }
    const std::vector<double>& y = iy->second;
    const std::size_t n = y.size();
    const double w = r.width, h = r.holdup, th = r.angle_deg * (std::numbers::pi / 180.0);
    const double dy = (y.back() - y.front()) / double(n - 1);
    bool uniform = dy > 0.0;
    for (std::size_t i = 1; i < n && uniform; ++i)
      uniform = std::abs(y[i] - y[i - 1] - dy) <= 1e-6 * dy;
    if (!uniform || std::abs(y.front() + y.back() - w) > 1e-6 * w) {
      skip("profile grid is not uniform and symmetric about W/2");
      continue;
    }
    // Symmetrised profile (the walls are alike; the mean rolls are not exactly symmetric).
    std::vector<double> u(n);
    for (std::size_t i = 0; i < n; ++i) u[i] = 0.5 * (iu->second[i] + iu->second[n - 1 - i]);
    bool finite = true;
    for (double v : u) finite = finite && std::isfinite(v);
    if (!finite) {
      skip("profile vx_y has non-finite values");
      continue;
    }
    // Steady balance of the model (docs/continuum.md, eq. 2) integrated from the centre, where
    // the stress vanishes by symmetry: T(y) = int_y^{W/2} H [sin - cos mu_b(Fr_b(u))] dy'.
    const double cs = std::cos(th), sn = std::sin(th), shc = std::sqrt(h * cs);
    const std::size_t half = n / 2; // cells 0 .. half-1 lie in the lower half
    std::vector<double> src(half);
    for (std::size_t i = 0; i < half; ++i)
      src[i] = h * (sn - cs * basal_friction(basal_velocity(u[i], h) / shc));
    std::vector<TransverseViscosityPoint> pts;
    double stress = 0.0, ss = 0.0;
    for (std::size_t j = half - 1; j-- > 0;) { // face between cells j and j + 1
      stress += src[j + 1] * dy;
      TransverseViscosityPoint p;
      p.holdup = h;
      p.theta = th;
      p.y = 0.5 * (y[j] + y[j + 1]);
      p.u = 0.5 * (u[j] + u[j + 1]);
      p.shear_rate = (u[j + 1] - u[j]) / dy;
      p.stress = stress;
      p.source = r.path;
      ss += p.shear_rate * p.shear_rate;
      pts.push_back(p);
    }
    const double scale = std::sqrt(ss / double(pts.size()));
    if (!(scale > 0.0)) {
      skip("flat profile (no shear)");
      continue;
    }
    for (auto& p : pts) p.scale = scale;
    out.insert(out.end(), pts.rbegin(), pts.rend());
  }
  return out;
}

namespace {
// Residual: the shear rate the closure gives the measured stress, T / eta(u), minus the DEM's,
// in units of the run's RMS shear rate. Internal parameters ln a, ln b keep eta > 0.
class ViscosityResidual final : public Residual {
public:
  explicit ViscosityResidual(const std::vector<TransverseViscosityPoint>& p) : p_(p) {}
  std::size_t n() const override { return p_.size(); }
  std::size_t p() const override { return 2; }
  std::vector<std::string> names() const override { return {"a", "b"}; }
  void evaluate(const double* x, double* f) const noexcept override {
    const double a = std::exp(x[0]), b = std::exp(x[1]);
    for (std::size_t i = 0; i < p_.size(); ++i) {
      const auto& q = p_[i];
      const double eta = a * q.dense_factor() + b * q.kinetic_factor();
      f[i] = (q.stress / eta - q.shear_rate) / q.scale;
    }
  }
  void jacobian(const double* x, double* jac) const noexcept override {
    const double a = std::exp(x[0]), b = std::exp(x[1]);
    for (std::size_t i = 0; i < p_.size(); ++i) {
      const auto& q = p_[i];
      const double eta = a * q.dense_factor() + b * q.kinetic_factor();
      const double d = -q.stress / (eta * eta * q.scale);
      jac[2 * i] = d * a * q.dense_factor();
      jac[2 * i + 1] = d * b * q.kinetic_factor();
    }
  }
  void to_physical(const double* u, double* x, double* dxdu) const noexcept override {
    for (int j = 0; j < 2; ++j) dxdu[j] = x[j] = std::exp(u[j]);
  }
  void to_internal(const double* x, double* u) const noexcept override {
    for (int j = 0; j < 2; ++j) u[j] = std::log(x[j]);
  }

private:
  const std::vector<TransverseViscosityPoint>& p_;
};
} // namespace

FitResult fit_transverse_viscosity(const std::vector<TransverseViscosityPoint>& points,
                                   const FitOptions& options) {
  if (points.size() <= 2)
    throw InputError("transverse viscosity: " + std::to_string(points.size()) +
                     " profile points, not enough for a and b");
  ViscosityResidual res(points);
  const std::vector<double> sigma(points.size(), 1.0); // the residuals are already scaled
  NlinearFit fit(res, sigma, options);
  FitResult r = fit.solve({0.3, 0.03});
  r.model = "transverse viscosity";
  return r;
}

} // namespace chute::calibration
