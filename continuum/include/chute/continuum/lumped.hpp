#pragma once
/// @file
/// @brief Lumped (width- and depth-averaged) model of the confined chute (docs/continuum.md,
/// "Lumped model").
///
/// Per unit length, the momentum balance of the whole flowing layer is (units D = m = g = 1)
///   dV/dt = cos(theta) [ tan(theta) - mu_b(Fr_b) - mu_w(Fr_w) lambda(Fr) ]              (1)
/// with V = V_L, V_b = BoundaryVelocity_b(V, H), V_w = WallVelocity(V, H, theta) (the linear
/// law or the saturating Froude law, docs/calibration.md eq. (V1)),
/// Fr_x = V_x / sqrt(H cos(theta)) (paper, sec. 6) and lambda = WallLoad(H, W, Fr_L). Its steady
/// state is the DEM balance tan(theta) = mu_b + mu_w lambda. Without side walls the wall terms are
/// dropped (and never built): dV/dt = cos(theta) [tan(theta) - mu_b(Fr_b)].
#include <optional>

#include "chute/continuum/calibration.hpp"
#include "chute/continuum/prediction.hpp"

namespace chute::continuum {

/// The closures at one V_L.
struct LumpedState {
  double V_L, V_b, V_w, Fr_b, Fr_w, Fr_L, mu_b, mu_w, lambda;
};

class LumpedModel {
public:
  LumpedModel(const Calibration& calib, const Scene& scene);

  /// mu_b + mu_w lambda at V (the friction the boundaries give).
  double friction(double v) const noexcept;
  /// d friction / dV (analytic).
  double friction_dv(double v) const noexcept;
  /// Algebraic balance r(V) = tan(theta) - friction(V); steady state r = 0.
  double balance(double v) const noexcept { return tan_ - friction(v); }
  /// Right-hand side of (1) and its derivative (the dense Jacobian, analytic).
  double rhs(double v) const noexcept { return cos_ * balance(v); }
  double rhs_dv(double v) const noexcept { return -cos_ * friction_dv(v); }
  LumpedState state(double v) const noexcept;

  bool has_walls() const noexcept { return walls_.has_value(); }
  double froude_scale() const noexcept { return sqrt_hc_; } // sqrt(H cos theta)
  const Scene& scene() const noexcept { return scene_; }

private:
  struct WallTerms { // exists only for a scene with side walls
    chute::laws::WallFriction mu_w;
    chute::laws::WallVelocity v_w;
    chute::laws::WallLoad load;
    double gain_w; // the linear law's slope / H^alpha, constant along a prediction
  };
  Scene scene_;
  double cos_, tan_, sqrt_hc_;
  chute::laws::WallFriction mu_b_;
  chute::laws::BoundaryVelocity v_b_;
  std::optional<WallTerms> walls_;
  double wall_froude(double v) const noexcept;    // Fr_w(V)
  double wall_froude_dv(double v) const noexcept; // d Fr_w / dV
};

/// Where the algebraic balance has its first root from rest (V = 0 upward):
/// arrested (r(0) <= 0), runaway (r > 0 up to Fr_L = froude_cap), or steady with a bracket.
struct BalanceScan {
  Status status;
  double v_lo = 0.0, v_hi = 0.0; // r(v_lo) > 0 >= r(v_hi) when steady
};
BalanceScan scan_balance(const LumpedModel& model, double froude_cap) noexcept;

/// The runaway limit for the scene's H and W: the smallest theta with no steady state, by
/// bisection on the algebraic balance (to 1e-9 rad). NaN when the flow never runs away below
/// 89.9 deg (e.g. a wall load growing with Fr).
double limiting_angle(const Calibration& calib, Scene scene, double froude_cap = 1e8);

/// Steady state by KINSOL (Newton with line search, dense 1x1, analytic Jacobian, V >= 0) from
/// the guess v0. Throws RunError with the KINSOL flag name on failure.
double solve_balance_kinsol(const LumpedModel& model, double v0);

/// Integrates (1) with CVODE (BDF, dense, analytic Jacobian) from opt.start_velocity until
/// equilibrium (Newton distance |r/r'| <= rtol V + atol), arrest (root V = 0) or runaway (root
/// Fr_L = froude_cap). Returns status, V and time.
struct LumpedIntegration {
  Status status;
  double v, t;
  long steps;
};
LumpedIntegration integrate_lumped(const LumpedModel& model, const LumpedOptions& opt);

/// The full lumped prediction: scan, KINSOL, CVODE, cross-check, closures at the root,
/// relaxation time, limiting angle when runaway. theta < 0 is solved at |theta| and mirrored
/// (velocities negative: the flow runs towards -x).
Prediction predict_lumped(const Calibration& calib, const Scene& scene,
                          const LumpedOptions& opt = {});
/// The mirror step of a theta < 0 prediction made at |theta| (shared with the transverse model).
Prediction mirror_negative_angle(Prediction p, const Scene& scene);

} // namespace chute::continuum
