#pragma once
// The fits of the calibration (issue 6): the wall-friction law mu(Fr), the mean-velocity
// scaling law, the boundary-velocity and slip relations, and the side-wall load. Each returns
// a FitResult whose ok() says whether the numbers may be used.
#include <optional>
#include <string>
#include <vector>

#include "chute/calibration/data.hpp"
#include "chute/calibration/nlinear_fit.hpp"
#include "chute/laws/closures.hpp"
#include "chute/laws/paper.hpp"

namespace chute::calibration {

/// The paper's constants (chute/laws/paper.hpp), printed alongside every fit (listed in
/// docs/calibration.md, "The fitted laws").
namespace paper = laws::paper;

// ---------------------------------------------------------------- 1. mu(Fr)
/// Residual of mu(Fr) = mu_min + (mu_sat - mu_min) Fr / (Fr + Fr0) (paper, sec. 6, eq. "fit").
/// Internal parameters (mu_min, ln Fr0[, mu_sat]): the logarithm keeps Fr0 > 0 whatever the
/// start; the covariance is mapped back to Fr0 (first order, exact at the optimum).
class FrictionResidual final : public Residual {
public:
  /// mu_sat_fixed: NaN = free (3 parameters), else held at this value (2 parameters).
  FrictionResidual(std::vector<double> fr, std::vector<double> mu, double mu_sat_fixed);
  std::size_t n() const override { return fr_.size(); }
  std::size_t p() const override { return free_sat_ ? 3 : 2; }
  std::vector<std::string> names() const override;
  void evaluate(const double* u, double* f) const noexcept override;
  void jacobian(const double* u, double* jac) const noexcept override;
  bool has_fvv() const override { return true; }
  void fvv(const double* u, const double* v, double* out) const noexcept override;
  void to_physical(const double* u, double* x, double* dxdu) const noexcept override;
  void to_internal(const double* x, double* u) const noexcept override;
  double identifiability_scale(std::size_t j, const double* x) const noexcept override;
  laws::WallFriction law(const double* u) const noexcept;

private:
  std::vector<double> fr_, mu_;
  double mu_sat_;
  bool free_sat_;
};

struct FrictionOptions {
  std::optional<double> mu_sat;             ///< fixed value; nullopt = free
  std::optional<std::vector<double>> start; ///< mu_min, fr0[, mu_sat]; default: a grid search
  FitOptions fit;
  /// The fit is not identifiable when the data span less than this fraction of the transition
  /// s = Fr/(Fr + Fr0) from mu_min (s = 0) to mu_sat (s = 1): Fr0 would be set by extrapolation
  /// (all Fr << Fr0, all Fr >> Fr0, or a single Fr).
  double min_transition_coverage = 0.1;
};

/// Fits mu(Fr) to the points. The result has parameters mu_min, fr0, mu_sat (mu_sat marked fixed
/// with stderr 0 when held) and a 3x3 covariance in that order. Throws InputError when there are
/// not more points than free parameters.
FitResult fit_friction(const std::vector<FrictionPoint>& points, const FrictionOptions& options,
                       const std::string& model = "friction");
laws::WallFriction friction_law(const FitResult& r);

/// Do the basal and side-wall fits describe one law (the paper's collapse)? chi2 of the
/// parameter difference with the summed covariances, over the free parameters.
struct CollapseTest {
  double chi2 = 0.0;
  std::size_t dof = 0;
  double p_value = 1.0;
  std::string summary;
};
CollapseTest collapse_test(const FitResult& basal, const FitResult& wall);

// ---------------------------------------------------------------- 2. V_L scaling
/// Residual of V_L = H^alpha (a + b sin theta) (paper, sec. 3). Parameters alpha, a, b.
class ScalingResidual final : public Residual {
public:
  ScalingResidual(std::vector<ScalingPoint> pts);
  std::size_t n() const override { return pts_.size(); }
  std::size_t p() const override { return 3; }
  std::vector<std::string> names() const override { return {"alpha", "a", "b"}; }
  void evaluate(const double* x, double* f) const noexcept override;
  void jacobian(const double* x, double* jac) const noexcept override;
  bool has_fvv() const override { return true; }
  void fvv(const double* x, const double* v, double* out) const noexcept override;
  double identifiability_scale(std::size_t j, const double* x) const noexcept override;

private:
  std::vector<ScalingPoint> pts_;
};

struct ScalingOptions {
  std::optional<double> alpha;              ///< fixed exponent (the fit is then linear in a, b)
  std::optional<std::vector<double>> start; ///< alpha, a, b
  FitOptions fit;
};
FitResult fit_scaling(const std::vector<ScalingPoint>& points, const ScalingOptions& options = {});
laws::ScalingLaw scaling_law(const FitResult& r);

// ---------------------------------------------------------------- 3. linear relations
/// Weighted straight line y = slope x + intercept in closed form (centred normal equations),
/// with the same covariance scaling and conditioning check as the nonlinear path.
FitResult fit_line(const std::vector<double>& x, const std::vector<double>& y,
                   const std::vector<double>& sigma, const std::string& model,
                   const FitOptions& options = {});
/// The same line through the GSL wrapper (used by the tests to cross-check fit_line).
FitResult fit_line_gsl(const std::vector<double>& x, const std::vector<double>& y,
                       const std::vector<double>& sigma, const std::string& model,
                       const FitOptions& options = {});

/// V_b (or V_w) against V_L / H^alpha (paper, eq. vbw_eq). Runs without the keys are skipped.
FitResult fit_boundary_velocity(const std::vector<runfile::RunSummary>& runs, Boundary which,
                                double alpha, std::vector<SkippedInput>& skipped);
/// The saturating side-wall law Fr_w = Fr_L (r0 + (1 - r0) Fr_L^2 / (Fr_L^2 + F1^2))
/// (closures.hpp SaturatingWallVelocity, docs/calibration.md eq. (V1)), GSL weighted least
/// squares on Fr_w = V_w / sqrt(g H cos theta) with V_w's errors; F1 fitted as ln F1 (F1 > 0).
/// Parameters r0, f1. Runs without V_w (positive V_w_stderr), V_L > 0 or holdup are skipped;
/// throws InputError with fewer than 3 usable runs.
FitResult fit_wall_velocity_saturating(const std::vector<runfile::RunSummary>& runs,
                                       std::vector<SkippedInput>& skipped,
                                       const FitOptions& options = {});
/// Fr_b against g_b / sqrt(T_b) (paper, sec. 6: the slip law of chute/laws/paper.hpp), only points
/// with Fr_b >= min_fr (the paper: the correlation fails below Fr ~ 2, dense flows).
FitResult fit_slip(const std::vector<runfile::RunSummary>& runs, double min_fr,
                   std::vector<SkippedInput>& skipped);

// ---------------------------------------------------------------- 4. wall load
/// lambda / lambda_h = c0 + c1 Fr^p with lambda_h = H/(phi W), Fr = V_L / sqrt(g H cos theta)
/// (closures.hpp WallLoad). p is kept free only when that fit converges, is identifiable and
/// has stderr(p) < p_free_max_rel |p|; otherwise p is fixed at 1 or 2, whichever gives the lower
/// chi2 (the fit is then linear in c0, c1). The choice and the reason are in the warnings.
struct WallLoadOptions {
  double phi = laws::WallLoad{}.phi;
  double p_free_max_rel = 0.25;
  FitOptions fit;
  /// direct: lambda/lambda_h = c0 + c1 Fr^p fitted to lambda. moment: the walls carry K times
  /// the weight's first moment, lambda = 2 K z_cm / W (docs/calibration.md, "Wall load"): K
  /// from lambda and z_cm, the expansion 2 phi z_cm / H - 1 = a Fr^p from z_cm; the same law
  /// with c0 = K, c1 = K a. expansion: K as in moment, z_cm = H/(2 phi) + a V_L^2/(g cos theta)
  /// fitted to z_cm (closures.hpp WallLoadExpansion): two constants, K and a.
  std::string route = "direct";
};
FitResult fit_wall_load(const std::vector<runfile::RunSummary>& runs,
                        const WallLoadOptions& options, std::vector<SkippedInput>& skipped);
FitResult fit_wall_load_moment(const std::vector<runfile::RunSummary>& runs,
                               const WallLoadOptions& options, std::vector<SkippedInput>& skipped);
/// Parameters K, a and phi (fixed); written as [wall_load] form = "moment_expansion".
FitResult fit_wall_load_expansion(const std::vector<runfile::RunSummary>& runs,
                                  const WallLoadOptions& options,
                                  std::vector<SkippedInput>& skipped);

// ---------------------------------------------------------------- 5. transverse viscosity
/// One face of a run's depth-averaged profile for the transverse viscosity
/// eta = H D (a sqrt(g H cos theta) + b |u|) of the transverse model (docs/calibration.md,
/// "Transverse viscosity").
struct TransverseViscosityPoint {
  double holdup = 0.0, theta = 0.0; ///< theta in radians
  double y = 0.0;                   ///< the face's distance from the near wall
  double u = 0.0, shear_rate = 0.0; ///< symmetrised profile at the face, du/dy
  double stress = 0.0;              ///< T the model's steady balance needs at the face
  double scale = 1.0;               ///< the run's RMS shear rate (residual unit)
  std::string source;
  double dense_factor() const noexcept;   ///< H sqrt(H cos theta), multiplies a
  double kinetic_factor() const noexcept; ///< H |u|, multiplies b
};
/// Per steady run with side walls and a profile vx_y(y) on a uniform grid symmetric about W/2:
/// the profile symmetrised about the centre line, and at each face of the lower half the stress
/// T(y) = int_y^{W/2} H [sin - cos mu_b(Fr_b(u))] dy' (the model's steady balance, zero flux at
/// the centre by symmetry) with the given basal closures. Runs without are skipped.
std::vector<TransverseViscosityPoint>
transverse_viscosity_points(const std::vector<runfile::RunSummary>& runs,
                            const laws::WallFriction& basal_friction,
                            const laws::BoundaryVelocity& basal_velocity,
                            std::vector<SkippedInput>& skipped);
/// Fits a, b > 0 (internally ln a, ln b): residual T / eta(u) - du/dy in units of the run's RMS
/// shear rate, every run weighted alike; covariance scaled by chi2/dof.
FitResult fit_transverse_viscosity(const std::vector<TransverseViscosityPoint>& points,
                                   const FitOptions& options = {});

// ---------------------------------------------------------------- all closures
struct ClosureOptions {
  FrictionOptions friction;
  double slip_min_fr = 2.0;
  WallLoadOptions wall_load;
  /// linear: V_w from the [boundary_velocity] line only (the default); saturating: also fit
  /// (V1) and write it as [wall_velocity], which the model then uses for V_w.
  std::string wall_velocity = "linear";
};
/// Everything the reduced model needs. A fit with no data is absent (and listed in `notes`); a
/// fit with data that fails is present with ok() == false.
struct Closures {
  std::optional<FitResult> friction, friction_basal, friction_wall;
  std::optional<CollapseTest> collapse;
  std::optional<FitResult> scaling, boundary_basal, boundary_wall, slip, wall_load;
  std::optional<FitResult> transverse_viscosity; ///< [transverse_stress] form "viscous"
  std::optional<FitResult> wall_velocity; ///< (V1), [wall_velocity]; only with "saturating"
  double alpha_used = paper::alpha; ///< exponent of V_L/H^alpha in the boundary-velocity fits
  std::vector<std::string> notes;
  std::vector<SkippedInput> skipped;
};
Closures fit_closures(const InputSet& inputs, const ClosureOptions& options);

} // namespace chute::calibration
