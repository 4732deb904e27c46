#pragma once
/// @file
/// @brief Transverse model: depth-averaged velocity u(y, t) across the channel, 0 <= y <= W
/// (docs/continuum.md, "Transverse model").
///
/// Per unit area of the base (units D = m = g = 1, stresses per grain density):
///   H du/dt = H [sin(theta) - cos(theta) mu_b(Fr_b(u)) r(u)] + dT/dy                      (2)
///   T(s) = Pi mu(I) s / s_eps,  s = du/dy,  s_eps = sqrt(s^2 + eps^2),  I = s_eps D / sqrt(P)
/// (form mu_i), or T(s, u) = H D (a sqrt(g H cos) + b |u|) s (form viscous, TransverseStress),
/// with the depth-integrated pressure Pi = cos(theta) H^2 / (2 phi) and the depth-averaged
/// pressure P = cos(theta) H / 2 of a hydrostatic column of height H / phi; mu(I) is the
/// Rheology law of the calibration. Side walls (paper sec. 6):
///   T(0) = + tau_w(u(0)),  T(W) = - tau_w(u(W)),  tau_w(u) = N_w mu_w(u / sqrt(H cos)) r(u),
///   N_w = lambda H W cos(theta) / 2  (each wall carries half the load lambda M g cos(theta)),
/// so the width average of (2) is the lumped balance. r(u) = u / sqrt(u^2 + u_r^2) makes
/// friction oppose motion and vanish smoothly at rest. The local basal slip velocity uses the
/// basal BoundaryVelocity closure on the local u (depth is not resolved); the wall velocity is
/// resolved, V_w = u(0), so the wall BoundaryVelocity closure is not used.
///
/// Discretisation: vertex-centred finite volumes, N cells, nodes y_i = i W / N (both walls are
/// nodes with half cells), two-point fluxes, second order in space. Method of lines with CVODE
/// BDF and a banded (tridiagonal) analytic Jacobian. The only non-local term, lambda(Fr_L) when
/// the wall load depends on Fr (c1 != 0), is left out of the Jacobian (modified Newton).
#include <functional>
#include <memory>
#include <vector>

#include "chute/continuum/calibration.hpp"
#include "chute/continuum/prediction.hpp"

namespace chute::continuum {

class TransverseModel {
public:
  /// Throws InputError for a periodic width (no walls: the profile has no transverse structure).
  TransverseModel(const Calibration& calib, const Scene& scene, int cells, double friction_reg);

  int nodes() const noexcept { return cells_ + 1; }
  int cells() const noexcept { return cells_; }
  double dy() const noexcept { return dy_; }
  double y(int i) const noexcept { return i * dy_; }
  double weight(int i) const noexcept { return (i == 0 || i == cells_) ? 0.5 * dy_ : dy_; }
  const Scene& scene() const noexcept { return scene_; }
  double froude_scale() const noexcept { return sqrt_hc_; }

  // Pointwise terms of (2) and their derivatives (for the Jacobian and for tests).
  double friction_sign(double u) const noexcept;    // r(u)
  double friction_sign_du(double u) const noexcept; // r'(u)
  double basal_velocity(double u) const noexcept;   // local V_b(u)
  double basal_friction(double u) const noexcept;   // mu_b(Fr_b(u)) r(u)
  double basal_source(double u) const noexcept;     // H [sin - cos mu_b r]
  double basal_source_du(double u) const noexcept;
  // T(s, u) at a face: s the shear rate, u the face velocity (the mean of its two nodes).
  double shear_stress(double s, double u) const noexcept;
  double shear_stress_ds(double s, double u) const noexcept;
  double shear_stress_du(double s, double u) const noexcept;
  double wall_friction(double u) const noexcept;          // mu_w(u / sqrt(H cos)) r(u)
  double wall_normal_force(double lambda) const noexcept; // N_w
  double wall_stress(double u, double lambda) const noexcept {
    return wall_normal_force(lambda) * wall_friction(u);
  }
  double wall_stress_du(double u, double lambda) const noexcept;
  double lambda(double mean_u) const noexcept; // WallLoad(H, W, Fr_L)
  double mean(const double* u) const noexcept; // width average (trapezoid)

  /// du/dt for all nodes.
  void rhs(double t, const double* u, double* dudt) const noexcept;
  /// Tridiagonal Jacobian of rhs: diag[i] = d f_i/d u_i, lower[i] = d f_i/d u_{i-1},
  /// upper[i] = d f_i/d u_{i+1}.
  void jacobian(const double* u, double* lower, double* diag, double* upper) const noexcept;

  /// Extra terms for manufactured solutions: a source S(t, y) per unit area added to the
  /// bracket of (2) and fluxes added to the wall stresses: T(0) = tau_w + left(t),
  /// T(W) = -tau_w + right(t).
  struct Forcing {
    std::function<double(double, double)> source;
    std::function<double(double)> left, right;
  };
  void set_forcing(Forcing f) { forcing_ = std::move(f); }

private:
  Scene scene_;
  int cells_;
  double dy_, cos_, sin_, sqrt_hc_, pi_, sqrt_p_, u_r_;
  chute::laws::WallFriction mu_b_, mu_w_;
  chute::laws::BoundaryVelocity v_b_;
  double gain_b_; // slope / H^alpha
  chute::laws::WallLoad load_;
  Rheology rheo_;
  TransverseStress stress_;
  double visc_dense_, visc_kinetic_; // viscous form: a H sqrt(H cos), b H
  Forcing forcing_;
};

/// CVODE (BDF, band mu = ml = 1, analytic Jacobian) on a TransverseModel.
class TransverseIntegrator {
public:
  TransverseIntegrator(const TransverseModel& model, const std::vector<double>& u0, double rtol,
                       double atol, long max_steps);
  ~TransverseIntegrator();
  TransverseIntegrator(const TransverseIntegrator&) = delete;
  TransverseIntegrator& operator=(const TransverseIntegrator&) = delete;
  /// Integrates to tout; returns the time reached. Throws RunError with the CVODE flag name.
  double advance(double tout);
  std::vector<double> state() const;
  long steps() const;

  struct Impl; // SUNDIALS objects; public name so the C callbacks can reach it

private:
  std::unique_ptr<Impl> impl_;
};

/// Transverse prediction: integrates (2) from rest or from the lumped steady state until the
/// profile is steady, the flow stops (max u < stop_velocity) or runs away (mean Fr > cap).
Prediction predict_transverse(const Calibration& calib, const Scene& scene,
                              const TransverseOptions& opt = {}, const LumpedOptions& lumped = {});

} // namespace chute::continuum
