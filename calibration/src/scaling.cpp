// Fit of the mean-velocity scaling V_L / sqrt(gD) = (H/D)^alpha (A + B sin theta) (paper, sec. 3)
// and the straight-line fits (closed form and through the GSL wrapper).
#include <gsl/gsl_multifit.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "chute/calibration/fits.hpp"
#include "chute/calibration/gsl_raii.hpp"
#include "chute/common/error.hpp"

namespace chute::calibration {

namespace {
std::string fmt(double v) {
  std::ostringstream os;
  os.precision(3);
  os << v;
  return os.str();
}
} // namespace

// ---------------------------------------------------------------- scaling residual
ScalingResidual::ScalingResidual(std::vector<ScalingPoint> pts) : pts_(std::move(pts)) {}

static laws::ScalingLaw make_law(const double* x) {
  laws::ScalingLaw s;
  s.alpha = x[0];
  s.a = x[1];
  s.b = x[2];
  return s;
}

void ScalingResidual::evaluate(const double* x, double* f) const noexcept {
  const auto law = make_law(x);
  for (std::size_t i = 0; i < pts_.size(); ++i)
    f[i] = law.velocity(pts_[i].holdup, pts_[i].theta) - pts_[i].v_l;
}

void ScalingResidual::jacobian(const double* x, double* jac) const noexcept {
  const auto law = make_law(x);
  for (std::size_t i = 0; i < pts_.size(); ++i) {
    const double h = pts_[i].holdup, t = pts_[i].theta;
    jac[i * 3 + 0] = law.d_dalpha(h, t);
    jac[i * 3 + 1] = law.d_da(h, t);
    jac[i * 3 + 2] = law.d_db(h, t);
  }
}

// d2V/dalpha2 = ln^2 H V, d2V/(dalpha da) = ln H H^alpha, d2V/(dalpha db) = ln H H^alpha sin theta.
void ScalingResidual::fvv(const double* x, const double* v, double* out) const noexcept {
  const auto law = make_law(x);
  for (std::size_t i = 0; i < pts_.size(); ++i) {
    const double h = pts_[i].holdup, t = pts_[i].theta, l = std::log(h);
    const double ha = std::pow(h, law.alpha);
    out[i] = l * l * law.velocity(h, t) * v[0] * v[0] + 2.0 * l * ha * v[0] * v[1] +
             2.0 * l * ha * std::sin(t) * v[0] * v[2];
  }
}

double ScalingResidual::identifiability_scale(std::size_t j, const double* x) const noexcept {
  // alpha is judged against at least 0.1 (a flat H dependence is a legitimate answer); the
  // constant a may vanish; the sin(theta) coefficient b carries the law.
  if (j == 0) return std::max(std::abs(x[0]), 0.1);
  if (j == 1) return 0.0;
  return std::abs(x[2]);
}

namespace {

// Weighted linear least squares y ~ X c with GSL (SVD), covariance scaled like the nonlinear
// path. Names label the columns.
FitResult linear_basis_fit(const std::vector<std::vector<double>>& cols,
                           const std::vector<double>& y, const std::vector<double>& sigma,
                           const std::vector<std::string>& names, const std::string& model,
                           const FitOptions& opt) {
  const std::size_t n = y.size(), k = cols.size();
  if (n <= k)
    throw InputError(model + ": the fit of " + std::to_string(k) +
                     " parameters needs more points than parameters (at least " +
                     std::to_string(k + 1) + "); got " + std::to_string(n));
  FitResult r;
  r.model = model;
  r.method = "closed form";
  r.n_points = n;
  r.dof = n - k;
  MatrixPtr X(gsl_matrix_alloc(n, k)), C(gsl_matrix_alloc(k, k));
  VectorPtr w(gsl_vector_alloc(n)), yv(gsl_vector_alloc(n)), c(gsl_vector_alloc(k));
  std::vector<double> wj(n * k);
  for (std::size_t i = 0; i < n; ++i) {
    gsl_vector_set(w.get(), i, 1.0 / (sigma[i] * sigma[i]));
    gsl_vector_set(yv.get(), i, y[i]);
    for (std::size_t j = 0; j < k; ++j) {
      gsl_matrix_set(X.get(), i, j, cols[j][i]);
      wj[i * k + j] = cols[j][i] / sigma[i];
    }
  }
  r.identifiable = check_conditioning(names, n, k, wj.data(), opt.max_condition, r.condition_number,
                                      r.problems, nullptr);
  std::unique_ptr<gsl_multifit_linear_workspace, decltype(&gsl_multifit_linear_free)> ws(
      gsl_multifit_linear_alloc(n, k), &gsl_multifit_linear_free);
  double chi2 = 0.0;
  const int st =
      gsl_multifit_wlinear(X.get(), w.get(), yv.get(), c.get(), C.get(), &chi2, ws.get());
  r.converged = st == GSL_SUCCESS;
  r.status = st == GSL_SUCCESS ? "success" : gsl_strerror(st);
  r.reason = "closed form (weighted linear least squares, SVD)";
  if (!r.converged) r.problems.push_back("linear least squares failed: " + r.status);
  r.residuals.resize(n);
  r.normalized_residuals.resize(n);
  r.chi2 = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    double m = 0.0;
    for (std::size_t j = 0; j < k; ++j) m += cols[j][i] * gsl_vector_get(c.get(), j);
    r.residuals[i] = m - y[i];
    r.normalized_residuals[i] = r.residuals[i] / sigma[i];
    r.chi2 += r.normalized_residuals[i] * r.normalized_residuals[i];
  }
  r.chi2_dof = r.chi2 / double(r.dof);
  const double scale = covariance_scale(opt.scaling, r.chi2_dof);
  r.covariance.resize(k * k);
  for (std::size_t i = 0; i < k; ++i)
    for (std::size_t j = 0; j < k; ++j)
      r.covariance[i * k + j] = gsl_matrix_get(C.get(), i, j) * scale;
  for (std::size_t j = 0; j < k; ++j) {
    const double s = std::sqrt(std::max(0.0, r.covariance[j * k + j]));
    r.params.push_back({names[j], gsl_vector_get(c.get(), j),
                        r.identifiable ? s : std::numeric_limits<double>::infinity(), false});
  }
  return r;
}

// Start by variable projection: for alpha on a grid the law is linear in (a, b).
std::vector<double> scaling_start(const std::vector<ScalingPoint>& pts) {
  double best = std::numeric_limits<double>::infinity();
  std::vector<double> start{0.2, 0.0, 1.0};
  for (int k = 0; k <= 300; ++k) {
    const double alpha = -1.0 + 0.01 * k;
    double s11 = 0, s12 = 0, s22 = 0, s1y = 0, s2y = 0;
    for (const auto& p : pts) {
      const double w = 1.0 / (p.sigma * p.sigma), c1 = std::pow(p.holdup, alpha),
                   c2 = c1 * std::sin(p.theta);
      s11 += w * c1 * c1;
      s12 += w * c1 * c2;
      s22 += w * c2 * c2;
      s1y += w * c1 * p.v_l;
      s2y += w * c2 * p.v_l;
    }
    const double det = s11 * s22 - s12 * s12;
    if (!(std::abs(det) > 1e-12 * s11 * s22)) continue;
    const double a = (s22 * s1y - s12 * s2y) / det, b = (s11 * s2y - s12 * s1y) / det;
    double chi2 = 0;
    for (const auto& p : pts) {
      const double r = (std::pow(p.holdup, alpha) * (a + b * std::sin(p.theta)) - p.v_l) / p.sigma;
      chi2 += r * r;
    }
    if (chi2 < best) {
      best = chi2;
      start = {alpha, a, b};
    }
  }
  return start;
}

} // namespace

FitResult fit_scaling(const std::vector<ScalingPoint>& pts, const ScalingOptions& opt) {
  std::vector<double> sigma;
  for (const auto& p : pts) sigma.push_back(p.sigma);
  if (opt.alpha) {
    if (!std::isfinite(*opt.alpha))
      throw InputError(out_of_range_message("alpha", fmt(*opt.alpha), "free or a finite number"));
    std::vector<double> c1, c2, y;
    for (const auto& p : pts) {
      c1.push_back(std::pow(p.holdup, *opt.alpha));
      c2.push_back(c1.back() * std::sin(p.theta));
      y.push_back(p.v_l);
    }
    FitResult r = linear_basis_fit({c1, c2}, y, sigma, {"a", "b"}, "scaling", opt.fit);
    std::vector<double> c(9, 0.0);
    for (std::size_t i = 0; i < 2; ++i)
      for (std::size_t j = 0; j < 2; ++j) c[(i + 1) * 3 + j + 1] = r.covariance[i * 2 + j];
    r.covariance = c;
    r.params.insert(r.params.begin(), Parameter{"alpha", *opt.alpha, 0.0, true});
    return r;
  }
  if (pts.size() <= 3)
    throw InputError("scaling: the fit of 3 parameters (alpha, a, b) needs more points than "
                     "parameters (at least 4); got " +
                     std::to_string(pts.size()));
  ScalingResidual residual(pts);
  NlinearFit fit(residual, sigma, opt.fit);
  FitResult r = fit.solve(opt.start ? *opt.start : scaling_start(pts));
  r.model = "scaling";
  return r;
}

laws::ScalingLaw scaling_law(const FitResult& r) {
  laws::ScalingLaw s;
  s.alpha = r.value("alpha");
  s.a = r.value("a");
  s.b = r.value("b");
  return s;
}

// ---------------------------------------------------------------- straight lines
FitResult fit_line(const std::vector<double>& x, const std::vector<double>& y,
                   const std::vector<double>& sigma, const std::string& model,
                   const FitOptions& opt) {
  const std::size_t n = x.size();
  if (y.size() != n || sigma.size() != n) throw InputError("internal: ragged line-fit data");
  if (n <= 2)
    throw InputError(model +
                     ": a straight-line fit needs more points than parameters (at least "
                     "3); got " +
                     std::to_string(n));
  for (std::size_t i = 0; i < n; ++i) {
    if (!(sigma[i] > 0.0) || !std::isfinite(sigma[i]))
      throw InputError(model + ": " +
                       out_of_range_message("sigma of point " + std::to_string(i + 1),
                                            fmt(sigma[i]), "finite and > 0"));
    if (!std::isfinite(x[i]) || !std::isfinite(y[i]))
      throw InputError(model + ": point " + std::to_string(i + 1) + " is not finite");
  }
  FitResult r;
  r.model = model;
  r.method = "closed form";
  r.n_points = n;
  r.dof = n - 2;
  r.converged = true;
  r.status = "success";
  r.reason = "closed form (weighted normal equations about the weighted mean of x)";
  // Centring x on its weighted mean makes the normal equations diagonal (no cancellation):
  //   slope = Sxy/Sxx, intercept = ym - slope xm, var(slope) = 1/Sxx,
  //   var(intercept) = 1/W + xm^2/Sxx, cov = -xm/Sxx.
  double W = 0, xm = 0, ym = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double w = 1.0 / (sigma[i] * sigma[i]);
    W += w;
    xm += w * x[i];
    ym += w * y[i];
  }
  xm /= W;
  ym /= W;
  double sxx = 0, sxy = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double w = 1.0 / (sigma[i] * sigma[i]);
    sxx += w * (x[i] - xm) * (x[i] - xm);
    sxy += w * (x[i] - xm) * (y[i] - ym);
  }
  std::vector<double> wj(n * 2);
  for (std::size_t i = 0; i < n; ++i) {
    wj[i * 2] = x[i] / sigma[i];
    wj[i * 2 + 1] = 1.0 / sigma[i];
  }
  r.identifiable = check_conditioning({"slope", "intercept"}, n, 2, wj.data(), opt.max_condition,
                                      r.condition_number, r.problems, nullptr) &&
                   sxx > 0.0;
  if (!(sxx > 0.0) && r.problems.empty())
    r.problems.push_back("all x values are equal: slope not identifiable");
  const double slope = sxx > 0 ? sxy / sxx : std::numeric_limits<double>::quiet_NaN();
  const double intercept = ym - slope * xm;
  r.residuals.resize(n);
  r.normalized_residuals.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    r.residuals[i] = slope * x[i] + intercept - y[i];
    r.normalized_residuals[i] = r.residuals[i] / sigma[i];
    r.chi2 += r.normalized_residuals[i] * r.normalized_residuals[i];
  }
  r.chi2_dof = r.chi2 / double(r.dof);
  const double scale = covariance_scale(opt.scaling, r.chi2_dof);
  r.covariance = {scale / sxx, -scale * xm / sxx, -scale * xm / sxx,
                  scale * (1.0 / W + xm * xm / sxx)};
  r.params = {{"slope", slope, std::sqrt(r.covariance[0]), false},
              {"intercept", intercept, std::sqrt(r.covariance[3]), false}};
  if (!r.identifiable)
    for (auto& p : r.params) p.stderr_ = std::numeric_limits<double>::infinity();
  return r;
}

namespace {
class LineResidual final : public Residual {
public:
  LineResidual(const std::vector<double>& x, const std::vector<double>& y) : x_(x), y_(y) {}
  std::size_t n() const override { return x_.size(); }
  std::size_t p() const override { return 2; }
  std::vector<std::string> names() const override { return {"slope", "intercept"}; }
  void evaluate(const double* c, double* f) const noexcept override {
    for (std::size_t i = 0; i < x_.size(); ++i) f[i] = c[0] * x_[i] + c[1] - y_[i];
  }
  void jacobian(const double*, double* jac) const noexcept override {
    for (std::size_t i = 0; i < x_.size(); ++i) {
      jac[i * 2] = x_[i];
      jac[i * 2 + 1] = 1.0;
    }
  }
  bool has_fvv() const override { return true; }
  void fvv(const double*, const double*, double* out) const noexcept override {
    std::fill(out, out + x_.size(), 0.0);
  }
  double identifiability_scale(std::size_t, const double*) const noexcept override { return 0.0; }

private:
  const std::vector<double>& x_;
  const std::vector<double>& y_;
};
} // namespace

FitResult fit_line_gsl(const std::vector<double>& x, const std::vector<double>& y,
                       const std::vector<double>& sigma, const std::string& model,
                       const FitOptions& opt) {
  LineResidual res(x, y);
  NlinearFit fit(res, sigma, opt);
  FitResult r = fit.solve({0.0, 0.0});
  r.model = model;
  return r;
}

} // namespace chute::calibration
