#pragma once
// Weighted nonlinear least squares: a small RAII wrapper around GSL's gsl_multifit_nlinear
// (trust region; Levenberg-Marquardt with or without geodesic acceleration), with analytic
// Jacobians, weights 1/sigma^2 from the measured standard errors, the covariance
// (J^T W J)^-1 from gsl_multifit_nlinear_covar scaled by chi2/dof, and an identifiability
// verdict (rank, condition number, relative errors) so that a fit the data cannot constrain is
// reported, never returned as a silent answer.
//
// GSL's default error handler aborts; the library never changes it. Programs (chute's main,
// the test main) call gsl_set_error_handler_off() once, and every GSL status is checked here.
#include <cstddef>
#include <string>
#include <vector>

namespace chute::calibration {

/// A least-squares problem: n residuals f_i(x) = model_i(x) - data_i in p internal parameters.
/// The residuals are unweighted; NlinearFit applies the weights 1/sigma_i^2.
class Residual {
public:
  virtual ~Residual() = default;
  virtual std::size_t n() const = 0;
  virtual std::size_t p() const = 0;
  /// Names of the (physical) parameters, in order.
  virtual std::vector<std::string> names() const = 0;
  /// f_i = model_i(x) - data_i. Must not throw (it is called from C).
  virtual void evaluate(const double* x, double* f) const noexcept = 0;
  /// J_ij = d f_i / d x_j, row-major n x p. Must not throw.
  virtual void jacobian(const double* x, double* jac) const noexcept = 0;
  /// Second directional derivative fvv_i = sum_jk d2 f_i / dx_j dx_k v_j v_k (geodesic
  /// acceleration). Without it GSL uses finite differences.
  virtual bool has_fvv() const { return false; }
  virtual void fvv(const double* x, const double* v, double* out) const noexcept {}
  /// Maps internal parameters u to the physical ones x (e.g. fr0 = exp(u) keeps Fr0 > 0) and
  /// gives the diagonal dx/du for the covariance transform. Default: identity.
  virtual void to_physical(const double* u, double* x, double* dxdu) const noexcept;
  /// Inverse of to_physical (for starting values given in physical parameters).
  virtual void to_internal(const double* x, double* u) const noexcept;
  /// Scale against which a physical parameter's standard error is judged: the parameter is not
  /// identifiable when stderr > max_relative_error * scale. 0 = do not judge (e.g. intercepts).
  virtual double identifiability_scale(std::size_t j, const double* x) const noexcept;
};

enum class Method { lm, lm_accel };
/// How the covariance (J^T W J)^-1 is scaled: by chi2/dof (the sigmas give only relative
/// weights; the default, as in the issue), by max(1, chi2/dof) (GSL's example), or not at all
/// (the sigmas are trusted as absolute).
enum class CovarianceScaling { chi2_dof, max_one, none };

/// The factor the covariance is multiplied by: chi2/dof, max(1, chi2/dof) or 1.
inline double covariance_scale(CovarianceScaling scaling, double chi2_dof) noexcept {
  if (scaling == CovarianceScaling::chi2_dof) return chi2_dof;
  if (scaling == CovarianceScaling::max_one) return chi2_dof > 1.0 ? chi2_dof : 1.0;
  return 1.0;
}

std::string to_string(Method m);

struct FitOptions {
  Method method = Method::lm_accel;
  bool fallback = true; ///< if the fit is not ok(), retry once with the other method
  std::size_t max_iterations = 1000;
  double xtol = 1e-12; ///< GSL test: small relative step
  double gtol = 1e-12; ///< GSL test: small scaled gradient
  double ftol = 0.0;   ///< GSL test: small relative change of the cost
  double avmax = 0.75; ///< geodesic acceleration: largest |a|/|v| accepted
  CovarianceScaling scaling = CovarianceScaling::chi2_dof;
  double max_relative_error = 1.0; ///< stderr > this * scale: not identifiable
  double max_condition = 1e8;      ///< of the column-normalized weighted Jacobian
};

struct Parameter {
  std::string name;
  double value = 0.0;
  double stderr_ = 0.0; ///< standard error (covariance scaled as FitOptions::scaling); inf if
                        ///< the data do not constrain it at all
  bool fixed = false;   ///< held fixed (stderr_ = 0), not fitted
};

/// Everything a fit reports. `ok()` is what the CLI turns into an exit code.
struct FitResult {
  std::string model;
  std::vector<Parameter> params;
  std::vector<double> covariance;           ///< row-major, params.size()^2, in physical parameters
  std::vector<double> residuals;            ///< model - data, per point
  std::vector<double> normalized_residuals; ///< (model - data) / sigma
  double chi2 = 0.0;                        ///< sum of normalized_residuals^2
  double chi2_dof = 0.0;                    ///< chi2 / (n - p_free)
  std::size_t n_points = 0;
  std::size_t dof = 0;
  bool converged = false;
  bool identifiable = false;
  std::string status = "not run"; ///< "success" or GSL's message
  std::string reason;             ///< why the iteration stopped
  std::string method;             ///< "lm", "lm_accel" or "closed form"
  std::size_t iterations = 0;
  double condition_number = 0.0; ///< of the column-normalized weighted Jacobian
  std::vector<std::string>
      problems; ///< why the fit is not usable (not converged, not identifiable)
  std::vector<std::string> warnings; ///< things to know that do not make the fit unusable

  bool ok() const { return converged && identifiable; }
  const Parameter& param(const std::string& name) const; ///< throws std::out_of_range
  double value(const std::string& name) const { return param(name).value; }
  double stderr_of(const std::string& name) const { return param(name).stderr_; }
  /// Covariance between two parameters by name.
  double cov(const std::string& a, const std::string& b) const;
  /// Index of a parameter or params.size().
  std::size_t index(const std::string& name) const;
};

/// The wrapper. Construct with a problem and the standard errors of its data, then solve() from
/// a start. Owns the GSL workspace for the duration of each solve (RAII; no leaks on any path).
class NlinearFit {
public:
  NlinearFit(const Residual& residual, std::vector<double> sigma, FitOptions options = {});
  /// Fits from x0 (physical parameters). Never throws for a failed fit: the result says so.
  /// Throws chute::InputError for inconsistent sizes or non-positive sigma.
  FitResult solve(const std::vector<double>& x0) const;

private:
  FitResult solve_once(const std::vector<double>& u0, Method method) const;
  void finish(FitResult& r, const std::vector<double>& u, const double* weighted_jac,
              bool no_progress_at_start) const;
  const Residual& residual_;
  std::vector<double> sigma_;
  FitOptions options_;
};

/// Analysis of the weighted Jacobian shared by the GSL and the closed-form paths: condition
/// number of the column-normalized matrix (SVD) and, when it is too large, a description of the
/// near-degenerate parameter combination. Returns false when rank-deficient or ill-conditioned.
bool check_conditioning(const std::vector<std::string>& names, std::size_t n, std::size_t p,
                        const double* weighted_jac, double max_condition, double& condition,
                        std::vector<std::string>& problems, std::vector<bool>* unconstrained);

/// Finite-difference check of a Residual's analytic Jacobian (for tests): largest relative error.
double jacobian_error(const Residual& r, const std::vector<double>& u, double h = 1e-6);

} // namespace chute::calibration
