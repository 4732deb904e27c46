// Fit of the wall-friction law mu(Fr) = mu_min + (mu_sat - mu_min) / (1 + Fr0/Fr)
// (paper, sec. 6, eq. "fit"), on basal and side-wall points together or separately.
#include <gsl/gsl_cdf.h>
#include <gsl/gsl_linalg.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "chute/calibration/fits.hpp"
#include "chute/calibration/gsl_raii.hpp"
#include "chute/common/error.hpp"

namespace chute::calibration {

namespace {
std::string fmt(double v, int prec = 3) {
  std::ostringstream os;
  os.precision(prec);
  os << v;
  return os.str();
}
} // namespace

FrictionResidual::FrictionResidual(std::vector<double> fr, std::vector<double> mu,
                                   double mu_sat_fixed)
    : fr_(std::move(fr)), mu_(std::move(mu)), mu_sat_(mu_sat_fixed),
      free_sat_(std::isnan(mu_sat_fixed)) {}

std::vector<std::string> FrictionResidual::names() const {
  if (free_sat_) return {"mu_min", "fr0", "mu_sat"};
  return {"mu_min", "fr0"};
}

laws::WallFriction FrictionResidual::law(const double* u) const noexcept {
  laws::WallFriction w;
  w.mu_min = u[0];
  w.fr0 = std::exp(u[1]);
  w.mu_sat = free_sat_ ? u[2] : mu_sat_;
  return w;
}

void FrictionResidual::evaluate(const double* u, double* f) const noexcept {
  const laws::WallFriction w = law(u);
  for (std::size_t i = 0; i < fr_.size(); ++i) f[i] = w(fr_[i]) - mu_[i];
}

// With s = Fr/(Fr + Fr0) and u = ln Fr0: d mu/d mu_min = 1 - s, d mu/d mu_sat = s,
// d mu/du = Fr0 d mu/d Fr0 = -(mu_sat - mu_min) s (1 - s).
void FrictionResidual::jacobian(const double* u, double* jac) const noexcept {
  const laws::WallFriction w = law(u);
  const std::size_t p = this->p();
  for (std::size_t i = 0; i < fr_.size(); ++i) {
    jac[i * p + 0] = w.d_dmu_min(fr_[i]);
    jac[i * p + 1] = w.fr0 * w.d_dfr0(fr_[i]);
    if (free_sat_) jac[i * p + 2] = w.d_dmu_sat(fr_[i]);
  }
}

// Second derivatives (ds/du = -s(1-s)): d2/du2 = D (1-2s) s(1-s) with D = mu_sat - mu_min,
// d2/(d mu_min du) = s(1-s), d2/(d mu_sat du) = -s(1-s), all others zero.
void FrictionResidual::fvv(const double* u, const double* v, double* out) const noexcept {
  const laws::WallFriction w = law(u);
  const double d = w.mu_sat - w.mu_min;
  const double vs = free_sat_ ? v[2] : 0.0;
  for (std::size_t i = 0; i < fr_.size(); ++i) {
    const double s = w.saturation(fr_[i]), q = s * (1.0 - s);
    out[i] = 2.0 * v[0] * v[1] * q + v[1] * v[1] * d * (1.0 - 2.0 * s) * q - 2.0 * v[1] * vs * q;
  }
}

void FrictionResidual::to_physical(const double* u, double* x, double* dxdu) const noexcept {
  for (std::size_t j = 0; j < p(); ++j) {
    x[j] = u[j];
    dxdu[j] = 1.0;
  }
  x[1] = std::exp(u[1]);
  dxdu[1] = x[1];
}

void FrictionResidual::to_internal(const double* x, double* u) const noexcept {
  for (std::size_t j = 0; j < p(); ++j) u[j] = x[j];
  u[1] = x[1] > 0.0 ? std::log(x[1]) : std::numeric_limits<double>::quiet_NaN();
}

double FrictionResidual::identifiability_scale(std::size_t j, const double* x) const noexcept {
  // Friction coefficients are judged against at least 0.05 (a mu_min near 0 is legitimate).
  return j == 1 ? std::abs(x[1]) : std::max(std::abs(x[j]), 0.05);
}

namespace {

// Start for the nonlinear fit by variable projection: for Fr0 on a logarithmic grid the law is
// linear in mu_min (and mu_sat), solved in closed form; the Fr0 with the least chi2 wins.
std::vector<double> grid_start(const std::vector<FrictionPoint>& pts, double mu_sat_fixed) {
  const bool free_sat = std::isnan(mu_sat_fixed);
  double best = std::numeric_limits<double>::infinity();
  std::vector<double> start{0.2, 5.0};
  if (free_sat) start.push_back(0.6);
  for (int k = 0; k <= 140; ++k) {
    const double fr0 = std::pow(10.0, -3.0 + 7.0 * k / 140.0);
    double saa = 0, sab = 0, sbb = 0, sat = 0, sbt = 0;
    for (const auto& p : pts) {
      const double w = 1.0 / (p.sigma * p.sigma), s = p.fr / (p.fr + fr0);
      const double a = 1.0 - s, t = free_sat ? p.mu : p.mu - mu_sat_fixed * s;
      saa += w * a * a;
      sab += w * a * s;
      sbb += w * s * s;
      sat += w * a * t;
      sbt += w * s * t;
    }
    double mu_min, mu_sat = mu_sat_fixed;
    if (free_sat) {
      const double det = saa * sbb - sab * sab;
      if (!(std::abs(det) > 1e-14 * saa * sbb)) continue;
      mu_min = (sbb * sat - sab * sbt) / det;
      mu_sat = (saa * sbt - sab * sat) / det;
    } else {
      if (!(saa > 0)) continue;
      mu_min = sat / saa;
    }
    double chi2 = 0;
    for (const auto& p : pts) {
      const double s = p.fr / (p.fr + fr0), r = (mu_min + (mu_sat - mu_min) * s - p.mu) / p.sigma;
      chi2 += r * r;
    }
    if (chi2 < best) {
      best = chi2;
      start = {mu_min, fr0};
      if (free_sat) start.push_back(mu_sat);
    }
  }
  return start;
}

} // namespace

FitResult fit_friction(const std::vector<FrictionPoint>& pts, const FrictionOptions& opt,
                       const std::string& model) {
  const double mu_sat_fixed = opt.mu_sat ? *opt.mu_sat : std::numeric_limits<double>::quiet_NaN();
  if (opt.mu_sat && !(std::isfinite(*opt.mu_sat) && *opt.mu_sat > 0.0))
    throw InputError(out_of_range_message("mu_sat", fmt(*opt.mu_sat), "free or a number > 0"));
  const std::size_t p = opt.mu_sat ? 2 : 3;
  if (pts.size() <= p)
    throw InputError(model + ": the fit of " + std::to_string(p) +
                     " free parameters needs more points than parameters (at least " +
                     std::to_string(p + 1) + "); got " + std::to_string(pts.size()));
  std::vector<double> fr, mu, sigma;
  for (const auto& q : pts) {
    if (!(q.fr > 0.0) || !std::isfinite(q.fr))
      throw InputError(q.source + ": " + out_of_range_message("Fr", fmt(q.fr), "> 0"));
    if (!std::isfinite(q.mu)) throw InputError(q.source + ": mu is not finite");
    fr.push_back(q.fr);
    mu.push_back(q.mu);
    sigma.push_back(q.sigma);
  }
  FrictionResidual residual(fr, mu, mu_sat_fixed);
  std::vector<double> x0;
  if (opt.start) {
    x0 = *opt.start;
    if (x0.size() == 3 && opt.mu_sat) x0.resize(2); // a start mu_sat is ignored when held
    if (x0.size() != p)
      throw InputError("friction start: " + std::to_string(x0.size()) + " values given, " +
                       std::to_string(p) + " needed (mu_min, fr0" + (p == 3 ? ", mu_sat)" : ")"));
    if (!(x0[1] > 0.0)) throw InputError(out_of_range_message("start fr0", fmt(x0[1]), "> 0"));
  } else {
    x0 = grid_start(pts, mu_sat_fixed);
  }
  NlinearFit fit(residual, sigma, opt.fit);
  FitResult r = fit.solve(x0);
  r.model = model;

  // Insert the fixed mu_sat so that every friction result has mu_min, fr0, mu_sat (3x3 cov).
  if (opt.mu_sat) {
    std::vector<double> c(9, 0.0);
    for (std::size_t i = 0; i < 2; ++i)
      for (std::size_t j = 0; j < 2; ++j) c[i * 3 + j] = r.covariance[i * 2 + j];
    r.covariance = c;
    r.params.push_back({"mu_sat", *opt.mu_sat, 0.0, true});
  }

  // The transition actually covered by the data: s = Fr/(Fr + Fr0) from mu_min (0) to mu_sat (1).
  const double f0 = r.value("fr0");
  double smin = 1, smax = 0, frmin = fr[0], frmax = fr[0];
  for (double f : fr) {
    smin = std::min(smin, f / (f + f0));
    smax = std::max(smax, f / (f + f0));
    frmin = std::min(frmin, f);
    frmax = std::max(frmax, f);
  }
  if (std::isfinite(f0) && f0 > 0 && smax - smin < opt.min_transition_coverage) {
    r.identifiable = false;
    std::string where = smax < 0.5   ? "all Fr << Fr0: only the onset of the law is seen"
                        : smin > 0.5 ? "all Fr >> Fr0: only the saturation is seen"
                                     : "the Fr values are too close together";
    r.problems.push_back("not identifiable: the data cover " + fmt(100 * (smax - smin), 2) +
                         " % of the transition from mu_min to mu_sat (Fr from " + fmt(frmin) +
                         " to " + fmt(frmax) + ", Fr0 = " + fmt(f0) + "; " + where +
                         "), so Fr0 and the end values are set by extrapolation");
  }
  const double mmin = r.value("mu_min"), msat = r.value("mu_sat");
  if (mmin < 0.0) r.warnings.push_back("mu_min = " + fmt(mmin) + " < 0 (unphysical)");
  if (mmin > msat)
    r.warnings.push_back("mu_min = " + fmt(mmin) + " > mu_sat = " + fmt(msat) +
                         ": the friction falls with Fr");
  if (r.ok() && r.chi2_dof > 3.0)
    r.warnings.push_back("chi2/dof = " + fmt(r.chi2_dof) +
                         ": the scatter exceeds the standard errors; the errors are scaled up");
  return r;
}

laws::WallFriction friction_law(const FitResult& r) {
  laws::WallFriction w;
  w.mu_min = r.value("mu_min");
  w.fr0 = r.value("fr0");
  w.mu_sat = r.value("mu_sat");
  return w;
}

CollapseTest collapse_test(const FitResult& b, const FitResult& w) {
  CollapseTest t;
  std::vector<std::size_t> idx;
  for (std::size_t j = 0; j < b.params.size(); ++j)
    if (!(b.params[j].fixed && w.params[j].fixed)) idx.push_back(j);
  const std::size_t k = idx.size(), p = b.params.size();
  MatrixPtr c(gsl_matrix_alloc(k, k));
  VectorPtr d(gsl_vector_alloc(k)), y(gsl_vector_alloc(k));
  for (std::size_t i = 0; i < k; ++i) {
    gsl_vector_set(d.get(), i, b.params[idx[i]].value - w.params[idx[i]].value);
    for (std::size_t j = 0; j < k; ++j)
      gsl_matrix_set(c.get(), i, j,
                     b.covariance[idx[i] * p + idx[j]] + w.covariance[idx[i] * p + idx[j]]);
  }
  if (gsl_linalg_cholesky_decomp1(c.get()) != GSL_SUCCESS ||
      gsl_linalg_cholesky_solve(c.get(), d.get(), y.get()) != GSL_SUCCESS) {
    t.chi2 = std::numeric_limits<double>::quiet_NaN();
    t.p_value = std::numeric_limits<double>::quiet_NaN();
    t.summary = "basal vs wall: the summed covariance is not positive definite (no test)";
    return t;
  }
  for (std::size_t i = 0; i < k; ++i)
    t.chi2 += gsl_vector_get(d.get(), i) * gsl_vector_get(y.get(), i);
  t.dof = k;
  t.p_value = gsl_cdf_chisq_Q(t.chi2, double(k));
  t.summary = "basal vs wall parameters: chi2 = " + fmt(t.chi2) + " for " + std::to_string(k) +
              " dof, p = " + fmt(t.p_value) +
              (t.p_value < 0.01 ? " (the two boundaries do NOT share one law at 1 %)"
                                : " (consistent with one law, the paper's collapse)");
  return t;
}

} // namespace chute::calibration
