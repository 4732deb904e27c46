#include "chute/calibration/nlinear_fit.hpp"

#include <gsl/gsl_blas.h>
#include <gsl/gsl_errno.h>
#include <gsl/gsl_linalg.h>
#include <gsl/gsl_multifit_nlinear.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <sstream>
#include <stdexcept>

#include "chute/calibration/gsl_raii.hpp"
#include "chute/common/error.hpp"

namespace chute::calibration {

// ---------------------------------------------------------------- Residual defaults
void Residual::to_physical(const double* u, double* x, double* dxdu) const noexcept {
  for (std::size_t j = 0; j < p(); ++j) {
    x[j] = u[j];
    dxdu[j] = 1.0;
  }
}
void Residual::to_internal(const double* x, double* u) const noexcept {
  for (std::size_t j = 0; j < p(); ++j) u[j] = x[j];
}
double Residual::identifiability_scale(std::size_t j, const double* x) const noexcept {
  return std::abs(x[j]);
}

std::string to_string(Method m) {
  return m == Method::lm ? "lm" : "lm_accel";
}

// ---------------------------------------------------------------- FitResult
std::size_t FitResult::index(const std::string& name) const {
  for (std::size_t j = 0; j < params.size(); ++j)
    if (params[j].name == name) return j;
  return params.size();
}
const Parameter& FitResult::param(const std::string& name) const {
  const std::size_t j = index(name);
  if (j == params.size()) throw std::out_of_range("fit '" + model + "' has no parameter " + name);
  return params[j];
}
double FitResult::cov(const std::string& a, const std::string& b) const {
  const std::size_t i = index(a), j = index(b), p = params.size();
  if (i == p || j == p)
    throw std::out_of_range("fit '" + model + "' has no parameter " + a + "/" + b);
  return covariance[i * p + j];
}

// ---------------------------------------------------------------- C trampolines
namespace {

// GSL calls these with its own vectors; they are contiguous (stride 1, tda = p) because GSL
// allocates them, but a strided view would be copied rather than misread.
int f_trampoline(const gsl_vector* x, void* params, gsl_vector* f) {
  const auto* r = static_cast<const Residual*>(params);
  std::vector<double> xv(x->size), fv(f->size);
  for (std::size_t j = 0; j < x->size; ++j) xv[j] = gsl_vector_get(x, j);
  r->evaluate(xv.data(), fv.data());
  // A non-finite residual is returned as is: the trust-region step that produced it has
  // rho = NaN and is rejected, so the solver shrinks the region instead of stopping.
  for (std::size_t i = 0; i < f->size; ++i) gsl_vector_set(f, i, fv[i]);
  return GSL_SUCCESS;
}

int df_trampoline(const gsl_vector* x, void* params, gsl_matrix* jac) {
  const auto* r = static_cast<const Residual*>(params);
  std::vector<double> xv(x->size), jv(jac->size1 * jac->size2);
  for (std::size_t j = 0; j < x->size; ++j) xv[j] = gsl_vector_get(x, j);
  r->jacobian(xv.data(), jv.data());
  for (std::size_t i = 0; i < jac->size1; ++i)
    for (std::size_t j = 0; j < jac->size2; ++j) gsl_matrix_set(jac, i, j, jv[i * jac->size2 + j]);
  return GSL_SUCCESS;
}

int fvv_trampoline(const gsl_vector* x, const gsl_vector* v, void* params, gsl_vector* out) {
  const auto* r = static_cast<const Residual*>(params);
  std::vector<double> xv(x->size), vv(v->size), ov(out->size);
  for (std::size_t j = 0; j < x->size; ++j) {
    xv[j] = gsl_vector_get(x, j);
    vv[j] = gsl_vector_get(v, j);
  }
  r->fvv(xv.data(), vv.data(), ov.data());
  for (std::size_t i = 0; i < out->size; ++i) gsl_vector_set(out, i, ov[i]);
  return GSL_SUCCESS;
}

std::string fmt(double v) {
  std::ostringstream os;
  os.precision(3);
  os << v;
  return os.str();
}

std::string stop_reason(int status, int info, std::size_t iters, std::size_t max_iter) {
  if (status == GSL_SUCCESS) {
    switch (info) {
    case 1:
      return "converged: small step (xtol)";
    case 2:
      return "converged: small gradient (gtol)";
    case 3:
      return "converged: small change of the cost (ftol)";
    case GSL_ETOLF:
      return "converged: the cost cannot decrease further (machine precision)";
    case GSL_ETOLX:
      return "converged: the step cannot shrink further (machine precision)";
    case GSL_ETOLG:
      return "converged: the gradient is zero to machine precision";
    default:
      return "converged";
    }
  }
  if (status == GSL_EMAXITER && info == GSL_ENOPROG)
    return "no progress: not a single step reduced the cost from the start";
  if (status == GSL_EMAXITER)
    return "not converged: " + std::to_string(iters) + " iterations (maximum " +
           std::to_string(max_iter) + ")";
  return std::string("GSL error: ") + gsl_strerror(status);
}

} // namespace

// ---------------------------------------------------------------- conditioning
bool check_conditioning(const std::vector<std::string>& names, std::size_t n, std::size_t p,
                        const double* wjac, double max_condition, double& condition,
                        std::vector<std::string>& problems, std::vector<bool>* unconstrained) {
  if (unconstrained) unconstrained->assign(p, false);
  // Normalize the columns so that the units of the parameters do not enter the condition
  // number: what remains measures how independent the parameters' effects on the data are.
  MatrixPtr a(gsl_matrix_alloc(n, p));
  bool zero_column = false;
  for (std::size_t j = 0; j < p; ++j) {
    double norm = 0.0;
    for (std::size_t i = 0; i < n; ++i) norm += wjac[i * p + j] * wjac[i * p + j];
    norm = std::sqrt(norm);
    if (!(norm > 0.0) || !std::isfinite(norm)) {
      zero_column = true;
      if (unconstrained) (*unconstrained)[j] = true;
      problems.push_back("parameter " + names[j] +
                         " has no effect on the model at the optimum (zero Jacobian column): "
                         "not identifiable");
      norm = 1.0;
    }
    for (std::size_t i = 0; i < n; ++i) gsl_matrix_set(a.get(), i, j, wjac[i * p + j] / norm);
  }
  if (zero_column) {
    condition = std::numeric_limits<double>::infinity();
    return false;
  }
  MatrixPtr v(gsl_matrix_alloc(p, p));
  VectorPtr s(gsl_vector_alloc(p)), work(gsl_vector_alloc(p));
  if (gsl_linalg_SV_decomp(a.get(), v.get(), s.get(), work.get()) != GSL_SUCCESS) {
    condition = std::numeric_limits<double>::infinity();
    problems.push_back("the singular value decomposition of the Jacobian failed");
    return false;
  }
  const double smax = gsl_vector_get(s.get(), 0), smin = gsl_vector_get(s.get(), p - 1);
  condition = smin > 0.0 ? smax / smin : std::numeric_limits<double>::infinity();
  if (condition <= max_condition) return true;
  // Describe the combination the data do not determine: the right singular vector of the
  // smallest singular value (in normalized parameters).
  std::ostringstream os;
  os << (condition > 1e14 ? "rank-deficient" : "ill-conditioned") << " Jacobian (condition number "
     << fmt(condition) << " > " << fmt(max_condition)
     << "): the data do not determine the combination ";
  bool first = true;
  for (std::size_t j = 0; j < p; ++j) {
    const double c = gsl_matrix_get(v.get(), j, p - 1);
    if (std::abs(c) < 0.05) continue;
    if (unconstrained && condition > 1e14) (*unconstrained)[j] = true;
    os << (first ? "" : (c >= 0 ? " + " : " - ")) << (first && c < 0 ? "-" : "") << fmt(std::abs(c))
       << "*" << names[j];
    first = false;
  }
  os << " (normalized); not identifiable";
  problems.push_back(os.str());
  return false;
}

double jacobian_error(const Residual& r, const std::vector<double>& u, double h) {
  const std::size_t n = r.n(), p = r.p();
  std::vector<double> jac(n * p), f0(n), f1(n), f2(n);
  r.jacobian(u.data(), jac.data());
  double worst = 0.0;
  for (std::size_t j = 0; j < p; ++j) {
    std::vector<double> up = u, um = u;
    const double step = h * std::max(1.0, std::abs(u[j]));
    up[j] += step;
    um[j] -= step;
    r.evaluate(up.data(), f1.data());
    r.evaluate(um.data(), f2.data());
    for (std::size_t i = 0; i < n; ++i) {
      const double fd = (f1[i] - f2[i]) / (2 * step);
      const double e = std::abs(fd - jac[i * p + j]) / std::max(1e-8, std::abs(fd));
      worst = std::max(worst, e);
    }
  }
  return worst;
}

// ---------------------------------------------------------------- NlinearFit
NlinearFit::NlinearFit(const Residual& residual, std::vector<double> sigma, FitOptions options)
    : residual_(residual), sigma_(std::move(sigma)), options_(options) {
  if (sigma_.size() != residual_.n())
    throw InputError("internal: " + std::to_string(sigma_.size()) + " standard errors for " +
                     std::to_string(residual_.n()) + " points");
  for (std::size_t i = 0; i < sigma_.size(); ++i)
    if (!(sigma_[i] > 0.0) || !std::isfinite(sigma_[i]))
      throw InputError(out_of_range_message("sigma of point " + std::to_string(i + 1),
                                            fmt(sigma_[i]), "finite and > 0"));
  if (residual_.n() <= residual_.p())
    throw InputError("a fit of " + std::to_string(residual_.p()) +
                     " parameters needs more points "
                     "than parameters (at least " +
                     std::to_string(residual_.p() + 1) + "); got " + std::to_string(residual_.n()));
}

FitResult NlinearFit::solve(const std::vector<double>& x0) const {
  const std::size_t p = residual_.p();
  if (x0.size() != p)
    throw InputError("internal: start has " + std::to_string(x0.size()) + " values for " +
                     std::to_string(p) + " parameters");
  for (std::size_t j = 0; j < p; ++j)
    if (!std::isfinite(x0[j]))
      throw InputError(
          out_of_range_message("start value of " + residual_.names()[j], fmt(x0[j]), "finite"));
  std::vector<double> u0(p);
  residual_.to_internal(x0.data(), u0.data());
  for (std::size_t j = 0; j < p; ++j)
    if (!std::isfinite(u0[j]))
      throw InputError(out_of_range_message("start value of " + residual_.names()[j], fmt(x0[j]),
                                            "inside the parameter's domain"));
  FitResult r = solve_once(u0, options_.method);
  // A failed iteration (not converged, or stopped on a plateau where the Jacobian degenerates,
  // e.g. BoxBOD from NIST start 1 with plain LM) is retried once with the other method from the
  // same start; the second result is used only if it is usable, and says so.
  if (!r.ok() && options_.fallback) {
    const Method other = options_.method == Method::lm ? Method::lm_accel : Method::lm;
    FitResult r2 = solve_once(u0, other);
    if (r2.ok()) {
      r2.warnings.insert(r2.warnings.begin(),
                         to_string(options_.method) + " failed (" +
                             (r.problems.empty() ? r.reason : r.problems.front()) + "); " +
                             to_string(other) + " from the same start succeeded");
      return r2;
    }
  }
  return r;
}

FitResult NlinearFit::solve_once(const std::vector<double>& u0, Method method) const {
  const std::size_t n = residual_.n(), p = residual_.p();
  FitResult res;
  res.method = to_string(method);
  res.n_points = n;
  res.dof = n - p;

  gsl_multifit_nlinear_parameters params = gsl_multifit_nlinear_default_parameters();
  params.trs =
      method == Method::lm ? gsl_multifit_nlinear_trs_lm : gsl_multifit_nlinear_trs_lmaccel;
  params.avmax = options_.avmax;

  gsl_multifit_nlinear_fdf fdf{};
  fdf.f = f_trampoline;
  fdf.df = df_trampoline;
  fdf.fvv = residual_.has_fvv() ? fvv_trampoline : nullptr;
  fdf.n = n;
  fdf.p = p;
  fdf.params = const_cast<Residual*>(&residual_);

  NlinearWorkspacePtr w(gsl_multifit_nlinear_alloc(gsl_multifit_nlinear_trust, &params, n, p));
  if (!w) {
    res.status = "GSL could not allocate the workspace";
    res.problems.push_back(res.status);
    return res;
  }
  VectorPtr x(gsl_vector_alloc(p)), wts(gsl_vector_alloc(n));
  for (std::size_t j = 0; j < p; ++j) gsl_vector_set(x.get(), j, u0[j]);
  for (std::size_t i = 0; i < n; ++i) gsl_vector_set(wts.get(), i, 1.0 / (sigma_[i] * sigma_[i]));

  int status = gsl_multifit_nlinear_winit(x.get(), wts.get(), &fdf, w.get());
  int info = 0;
  if (status == GSL_SUCCESS)
    status = gsl_multifit_nlinear_driver(options_.max_iterations, options_.xtol, options_.gtol,
                                         options_.ftol, nullptr, nullptr, &info, w.get());
  res.iterations = gsl_multifit_nlinear_niter(w.get());
  res.status = status == GSL_SUCCESS ? "success" : gsl_strerror(status);
  res.reason = stop_reason(status, info, res.iterations, options_.max_iterations);
  res.converged = status == GSL_SUCCESS;

  const gsl_vector* xf = gsl_multifit_nlinear_position(w.get());
  std::vector<double> u(p);
  for (std::size_t j = 0; j < p; ++j) u[j] = gsl_vector_get(xf, j);
  for (double v : u)
    if (!std::isfinite(v)) {
      res.converged = false;
      res.reason += "; the parameters left the finite range";
      break;
    }
  const bool no_progress_at_start = status == GSL_EMAXITER && info == GSL_ENOPROG;
  if (!res.converged) res.problems.push_back("the fit did not converge: " + res.reason);

  // The weighted Jacobian at the final point, evaluated afresh (so covariance and
  // conditioning refer to exactly the reported parameters).
  std::vector<double> jac(n * p);
  residual_.jacobian(u.data(), jac.data());
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = 0; j < p; ++j) jac[i * p + j] /= sigma_[i];
  finish(res, u, jac.data(), no_progress_at_start);
  return res;
}

void NlinearFit::finish(FitResult& res, const std::vector<double>& u, const double* wjac,
                        bool no_progress_at_start) const {
  const std::size_t n = residual_.n(), p = residual_.p();
  const auto names = residual_.names();
  res.model = res.model.empty() ? "nonlinear" : res.model;

  std::vector<double> f(n);
  residual_.evaluate(u.data(), f.data());
  res.residuals = f;
  res.normalized_residuals.resize(n);
  res.chi2 = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    res.normalized_residuals[i] = f[i] / sigma_[i];
    res.chi2 += res.normalized_residuals[i] * res.normalized_residuals[i];
  }
  res.chi2_dof = res.chi2 / double(res.dof);
  if (!std::isfinite(res.chi2) && res.converged) {
    res.converged = false;
    res.problems.push_back("the fit did not converge: the residuals are not finite");
  }

  std::vector<bool> unconstrained;
  bool well = check_conditioning(names, n, p, wjac, options_.max_condition, res.condition_number,
                                 res.problems, &unconstrained);

  // Covariance of the internal parameters from GSL (QR with column pivoting). A column that is
  // numerically dependent (|R_kk| <= epsrel |R_11|) would make the inverse meaningless; its
  // parameters get an infinite standard error instead.
  MatrixPtr jm(gsl_matrix_alloc(n, p)), covar(gsl_matrix_alloc(p, p));
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = 0; j < p; ++j) gsl_matrix_set(jm.get(), i, j, wjac[i * p + j]);
  const bool deficient = !(res.condition_number < 1e14);
  const int cstatus = gsl_multifit_nlinear_covar(jm.get(), deficient ? 1e-14 : 0.0, covar.get());
  std::vector<double> cu(p * p);
  for (std::size_t i = 0; i < p; ++i)
    for (std::size_t j = 0; j < p; ++j) cu[i * p + j] = gsl_matrix_get(covar.get(), i, j);
  if (cstatus != GSL_SUCCESS) {
    res.problems.push_back(std::string("the covariance could not be computed: ") +
                           gsl_strerror(cstatus));
    well = false;
    std::fill(cu.begin(), cu.end(), std::numeric_limits<double>::quiet_NaN());
  }

  const double scale = covariance_scale(options_.scaling, res.chi2_dof);

  std::vector<double> x(p), d(p);
  residual_.to_physical(u.data(), x.data(), d.data());
  res.params.resize(p);
  res.covariance.assign(p * p, 0.0);
  for (std::size_t i = 0; i < p; ++i)
    for (std::size_t j = 0; j < p; ++j)
      res.covariance[i * p + j] = d[i] * cu[i * p + j] * d[j] * scale;
  for (std::size_t j = 0; j < p; ++j) {
    res.params[j].name = names[j];
    res.params[j].value = x[j];
    res.params[j].stderr_ = std::sqrt(std::max(0.0, res.covariance[j * p + j]));
    if (unconstrained[j] || std::isnan(res.covariance[j * p + j]))
      res.params[j].stderr_ = std::numeric_limits<double>::infinity();
  }
  if (well) {
    for (std::size_t j = 0; j < p; ++j) {
      const double s = residual_.identifiability_scale(j, x.data());
      if (s > 0.0 && !(res.params[j].stderr_ <= options_.max_relative_error * s)) {
        well = false;
        res.problems.push_back("parameter " + names[j] + " is not identifiable: standard error " +
                               fmt(res.params[j].stderr_) + " exceeds " +
                               fmt(100 * options_.max_relative_error) + " % of " + fmt(s));
      }
    }
  }
  // A trust-region iteration can stop on a small step far from a minimum (when the region has
  // collapsed). When the Jacobian is well conditioned, a Gauss-Newton step from the final point
  // predicts the remaining decrease g^T (J^T W J)^-1 g of the cost; it must be negligible.
  // The same test accepts a start that is already the minimum (GSL reports "no progress" when
  // not a single step can reduce the cost there).
  if ((res.converged || no_progress_at_start) && well && std::isfinite(res.chi2)) {
    std::vector<double> g(p, 0.0);
    for (std::size_t j = 0; j < p; ++j)
      for (std::size_t i = 0; i < n; ++i) g[j] += wjac[i * p + j] * res.normalized_residuals[i];
    double dec = 0.0;
    for (std::size_t i = 0; i < p; ++i)
      for (std::size_t j = 0; j < p; ++j) dec += g[i] * cu[i * p + j] * g[j];
    if (!res.converged && dec <= 1e-10 * std::max(1.0, res.chi2)) {
      res.converged = true;
      res.reason = "converged: the start is already the minimum (no step reduced the cost)";
      res.status = "success";
      res.problems.erase(res.problems.begin()); // the "did not converge" entry
    } else if (res.converged && dec > 1e-6 * std::max(1.0, res.chi2)) {
      res.converged = false;
      res.problems.push_back("the fit stopped (" + res.reason +
                             ") where a Gauss-Newton step "
                             "still predicts a chi2 decrease of " +
                             fmt(dec) + ": not a minimum");
      res.reason = "stopped away from a minimum";
    }
  }
  res.identifiable = well;
}

} // namespace chute::calibration
