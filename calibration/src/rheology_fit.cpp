// The fit of mu(I) = mu_s + (mu_2 - mu_s) / (1 + I0/I) (GDR MiDi 2004; Jop, Forterre &
// Pouliquen 2006) to the (I, mu) of the selected cells, through NlinearFit.
#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "chute/calibration/rheology.hpp"
#include "chute/common/error.hpp"

namespace chute::calibration {
namespace {

std::string fmt(double v, int prec = 3) {
  std::ostringstream os;
  os.precision(prec);
  os << v;
  return os.str();
}

/// Internal parameters (mu_s, mu_2, ln I0): the logarithm keeps I0 > 0 from any start. With
/// s = I/(I + I0): d mu/d mu_s = 1 - s, d mu/d mu_2 = s, d mu/d ln I0 = -(mu_2 - mu_s) s (1 - s).
class MuOfIResidual final : public Residual {
public:
  MuOfIResidual(const std::vector<double>& i, const std::vector<double>& mu) : i_(i), mu_(mu) {}
  std::size_t n() const override { return i_.size(); }
  std::size_t p() const override { return 3; }
  std::vector<std::string> names() const override { return {"mu_s", "mu_2", "i0"}; }
  void evaluate(const double* u, double* f) const noexcept override {
    const double i0 = std::exp(u[2]);
    for (std::size_t k = 0; k < i_.size(); ++k)
      f[k] = u[0] + (u[1] - u[0]) * i_[k] / (i_[k] + i0) - mu_[k];
  }
  void jacobian(const double* u, double* jac) const noexcept override {
    const double i0 = std::exp(u[2]);
    for (std::size_t k = 0; k < i_.size(); ++k) {
      const double s = i_[k] / (i_[k] + i0);
      jac[k * 3 + 0] = 1.0 - s;
      jac[k * 3 + 1] = s;
      jac[k * 3 + 2] = -(u[1] - u[0]) * s * (1.0 - s);
    }
  }
  // Second derivatives (ds/du = -s(1-s), q = s(1-s), D = mu_2 - mu_s): d2/du2 = D (1-2s) q,
  // d2/(d mu_s du) = q, d2/(d mu_2 du) = -q, the others zero.
  bool has_fvv() const override { return true; }
  void fvv(const double* u, const double* v, double* out) const noexcept override {
    const double i0 = std::exp(u[2]), d = u[1] - u[0];
    for (std::size_t k = 0; k < i_.size(); ++k) {
      const double s = i_[k] / (i_[k] + i0), q = s * (1.0 - s);
      out[k] =
          v[2] * v[2] * d * (1.0 - 2.0 * s) * q + 2.0 * v[0] * v[2] * q - 2.0 * v[1] * v[2] * q;
    }
  }
  void to_physical(const double* u, double* x, double* dxdu) const noexcept override {
    x[0] = u[0], x[1] = u[1], x[2] = std::exp(u[2]);
    dxdu[0] = dxdu[1] = 1.0, dxdu[2] = x[2];
  }
  void to_internal(const double* x, double* u) const noexcept override {
    u[0] = x[0], u[1] = x[1];
    u[2] = x[2] > 0.0 ? std::log(x[2]) : std::numeric_limits<double>::quiet_NaN();
  }
  // Friction coefficients judged against at least 0.05 (as the wall-friction fit does).
  double identifiability_scale(std::size_t j, const double* x) const noexcept override {
    return j == 2 ? std::abs(x[2]) : std::max(std::abs(x[j]), 0.05);
  }

private:
  const std::vector<double>& i_;
  const std::vector<double>& mu_;
};

// Start by variable projection: for I0 on a logarithmic grid the law is linear in (mu_s, mu_2),
// solved in closed form; the I0 with the least sum of squares wins.
std::vector<double> start(const std::vector<double>& in, const std::vector<double>& mu) {
  double best = std::numeric_limits<double>::infinity();
  std::vector<double> x{jop2006::mu_s, jop2006::mu_2, jop2006::i0};
  for (int g = 0; g <= 120; ++g) {
    const double i0 = std::pow(10.0, -5.0 + 7.0 * g / 120.0);
    double saa = 0, sab = 0, sbb = 0, sat = 0, sbt = 0;
    for (std::size_t k = 0; k < in.size(); ++k) {
      const double s = in[k] / (in[k] + i0), a = 1.0 - s;
      saa += a * a, sab += a * s, sbb += s * s, sat += a * mu[k], sbt += s * mu[k];
    }
    const double det = saa * sbb - sab * sab;
    if (!(std::abs(det) > 1e-14 * saa * sbb)) continue;
    const double ms = (sbb * sat - sab * sbt) / det, m2 = (saa * sbt - sab * sat) / det;
    double ss = 0;
    for (std::size_t k = 0; k < in.size(); ++k) {
      const double r = ms + (m2 - ms) * in[k] / (in[k] + i0) - mu[k];
      ss += r * r;
    }
    if (ss < best) best = ss, x = {ms, m2, i0};
  }
  return x;
}

} // namespace

FitResult fit_mu_of_i(const std::vector<double>& in, const std::vector<double>& mu,
                      const FitOptions& options) {
  if (in.size() != mu.size()) throw InputError("internal: ragged mu(I) data");
  if (in.size() <= 3)
    throw InputError("mu(I): the fit of 3 parameters needs at least 4 cells; got " +
                     std::to_string(in.size()));
  for (std::size_t k = 0; k < in.size(); ++k)
    if (!(in[k] > 0.0 && std::isfinite(in[k]) && std::isfinite(mu[k])))
      throw InputError("mu(I): cell " + std::to_string(k + 1) + " has I = " + fmt(in[k]) +
                       ", mu = " + fmt(mu[k]) + "; expected I > 0 and finite values");
  MuOfIResidual residual(in, mu);
  // Unit weights: the cells carry no standard errors; the covariance is scaled by chi2/dof,
  // i.e. set by the scatter about the law.
  NlinearFit fit(residual, std::vector<double>(in.size(), 1.0), options);
  FitResult r = fit.solve(start(in, mu));
  r.model = "mu(I)";

  // The share of the transition s = I/(I + I0) (0 at mu_s, 1 at mu_2) the cells cover.
  const double i0 = r.value("i0");
  const auto [lo, hi] = std::minmax_element(in.begin(), in.end());
  const double smin = *lo / (*lo + i0), smax = *hi / (*hi + i0);
  if (std::isfinite(i0) && i0 > 0.0 && smax - smin < 0.1) {
    r.identifiable = false;
    const std::string where = smax < 0.5   ? "all I << I0: only mu_s is seen"
                              : smin > 0.5 ? "all I >> I0: only mu_2 is seen"
                                           : "the I values are too close together";
    r.problems.push_back("not identifiable: the cells cover " + fmt(100 * (smax - smin), 2) +
                         " % of the transition from mu_s to mu_2 (I from " + fmt(*lo) + " to " +
                         fmt(*hi) + ", I0 = " + fmt(i0) + "; " + where +
                         "), so I0 and the end values are set by extrapolation");
  }
  const double ms = r.value("mu_s"), m2 = r.value("mu_2");
  if (ms < 0.0) r.warnings.push_back("mu_s = " + fmt(ms) + " < 0 (unphysical)");
  if (m2 < ms)
    r.warnings.push_back("mu_2 = " + fmt(m2) + " < mu_s = " + fmt(ms) + ": mu falls with I");
  return r;
}

} // namespace chute::calibration
