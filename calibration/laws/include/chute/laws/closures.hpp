#pragma once
// The closure laws of the confined chute, defined once: calibration fits them, the continuum
// model evaluates them. Units D = m = g = 1; angles in radians.
//
// Paper: "High-speed confined granular flows down inclines revisited" (shared/paper), section 6
// (sidewall and basal friction) for mu(Fr) and section 3 for the V_L scaling law. The default
// parameters are the paper's constants (paper.hpp).
#include <cmath>
#include <string>

#include "chute/laws/paper.hpp"

namespace chute::laws {

/// Froude number Fr = V / sqrt(g H cos(theta)) (paper, sec. 6). H is the holdup.
inline double froude(double velocity, double holdup, double theta) noexcept {
  return velocity / std::sqrt(holdup * std::cos(theta));
}

/// Wall-friction law mu(Fr) = mu_min + (mu_sat - mu_min) / (1 + Fr0/Fr) (paper, sec. 6, eq. for
/// mu_b and mu_w). Written as mu_min + (mu_sat - mu_min) Fr/(Fr + Fr0) so Fr -> 0 needs no
/// division by zero (mu(0) = mu_min).
struct WallFriction {
  double mu_min = paper::mu_min;
  double mu_sat = paper::mu_sat;
  double fr0 = paper::fr0;

  double operator()(double fr) const noexcept {
    const double f = fr < 0.0 ? 0.0 : fr;
    return mu_min + (mu_sat - mu_min) * f / (f + fr0);
  }
  /// d mu / d Fr, for analytic Jacobians.
  double d_dfr(double fr) const noexcept {
    const double f = fr < 0.0 ? 0.0 : fr;
    return (mu_sat - mu_min) * fr0 / ((f + fr0) * (f + fr0));
  }
  /// Saturation fraction s = Fr/(Fr + Fr0) in [0, 1): mu = mu_min + (mu_sat - mu_min) s.
  double saturation(double fr) const noexcept {
    const double f = fr < 0.0 ? 0.0 : fr;
    return f / (f + fr0);
  }
  /// Partial derivatives with respect to the parameters (analytic Jacobians of the fit).
  double d_dmu_min(double fr) const noexcept { return 1.0 - saturation(fr); }
  double d_dmu_sat(double fr) const noexcept { return saturation(fr); }
  double d_dfr0(double fr) const noexcept {
    const double f = fr < 0.0 ? 0.0 : fr;
    return -(mu_sat - mu_min) * f / ((f + fr0) * (f + fr0));
  }
};

/// Mean-velocity scaling V_L / sqrt(gD) = (H/D)^alpha (A + B sin(theta)) (paper, sec. 3).
struct ScalingLaw {
  double alpha = paper::alpha;
  double a = paper::a; // the printed A and B swapped (paper.hpp)
  double b = paper::b;
  double velocity(double holdup, double theta) const noexcept {
    return std::pow(holdup, alpha) * (a + b * std::sin(theta));
  }
  /// Partial derivatives with respect to the parameters (analytic Jacobians of the fit).
  double d_dalpha(double holdup, double theta) const noexcept {
    return std::log(holdup) * velocity(holdup, theta);
  }
  double d_da(double holdup, double /*theta*/) const noexcept { return std::pow(holdup, alpha); }
  double d_db(double holdup, double theta) const noexcept {
    return std::pow(holdup, alpha) * std::sin(theta);
  }
};

/// Boundary velocity closure V_boundary = slope * V_L / (H/D)^alpha + intercept (paper, sec. 6:
/// V_b and V_w scale with V_L / H^alpha).
struct BoundaryVelocity {
  double slope = paper::boundary_slope;
  double intercept = paper::boundary_intercept;
  double alpha = paper::alpha;
  double operator()(double mean_velocity, double holdup) const noexcept {
    return slope * mean_velocity / std::pow(holdup, alpha) + intercept;
  }
  double d_dv(double holdup) const noexcept { return slope / std::pow(holdup, alpha); }
};

/// Side-wall velocity in Froude variables, the saturating form (docs/calibration.md, eq. (V1)):
///   Fr_w = Fr_L (r0 + (1 - r0) Fr_L^2 / (Fr_L^2 + F1^2)),  Fr = V / sqrt(g H cos(theta)).
/// The wall layer slips at r0 times the core's Froude number in dense flow and at the core's
/// (ratio 1) once the flow has expanded, Fr_L >> F1. Odd in Fr_L; F1 enters squared.
struct SaturatingWallVelocity {
  double r0 = 0.35;
  double f1 = 30.0;
  /// s = Fr_L^2 / (Fr_L^2 + F1^2) in [0, 1): Fr_w = Fr_L (r0 + (1 - r0) s).
  double saturation(double fr_l) const noexcept {
    const double x2 = fr_l * fr_l;
    return x2 / (x2 + f1 * f1);
  }
  double froude(double fr_l) const noexcept {
    return fr_l * (r0 + (1.0 - r0) * saturation(fr_l)); // (V1)
  }
  /// d Fr_w / d Fr_L = r0 + (1 - r0) (Fr_L^4 + 3 Fr_L^2 F1^2) / (Fr_L^2 + F1^2)^2.
  double d_dfr(double fr_l) const noexcept {
    const double x2 = fr_l * fr_l, f2 = f1 * f1, q = x2 + f2;
    return r0 + (1.0 - r0) * (x2 * x2 + 3.0 * x2 * f2) / (q * q);
  }
  /// Partial derivatives with respect to the parameters (analytic Jacobians of the fit).
  double d_dr0(double fr_l) const noexcept { return fr_l * (1.0 - saturation(fr_l)); }
  double d_df1(double fr_l) const noexcept {
    const double x2 = fr_l * fr_l, q = x2 + f1 * f1;
    return -2.0 * (1.0 - r0) * fr_l * x2 * f1 / (q * q);
  }
};

/// The side-wall velocity closure: the linear law V_w = slope V_L / H^alpha + intercept (the
/// default, [boundary_velocity]) or the saturating Froude law (V1) ([wall_velocity] form =
/// "froude_saturating"). The form is chosen once, when the calibration file is read.
struct WallVelocity {
  enum class Form { linear, froude_saturating };
  Form form = Form::linear;
  BoundaryVelocity linear;
  SaturatingWallVelocity saturating;
  /// V_w at V_L for holdup H and angle theta.
  double operator()(double mean_velocity, double holdup, double theta) const noexcept {
    if (form == Form::linear) return linear(mean_velocity, holdup);
    const double s = std::sqrt(holdup * std::cos(theta));
    return s * saturating.froude(mean_velocity / s);
  }
};
/// The name the calibration file gives the form ([wall_velocity] form).
inline const char* to_string(WallVelocity::Form f) noexcept {
  return f == WallVelocity::Form::linear ? "linear" : "froude_saturating";
}

/// Side-wall load ratio lambda = F_y,walls / (M g cos(theta)).
/// Hydrostatic value lambda_h = H / (phi W) (an isotropic column of height H/phi against both
/// walls). The agitated flows load the walls more; the calibrated form is
///   lambda = lambda_h * (c0 + c1 * Fr^p),  Fr = V_L / sqrt(g H cos(theta)).
/// c0 = 1, c1 = 0 is the hydrostatic default.
struct WallLoad {
  double phi = 0.6; // packing fraction of the hydrostatic column
  double c0 = 1.0;
  double c1 = 0.0;
  double p = 1.0;
  double hydrostatic(double holdup, double width) const noexcept { return holdup / (phi * width); }
  double operator()(double holdup, double width, double fr) const noexcept {
    const double f = fr < 0.0 ? 0.0 : fr;
    return hydrostatic(holdup, width) * (c0 + c1 * std::pow(f, p));
  }
  double d_dfr(double holdup, double width, double fr) const noexcept {
    const double f = fr <= 0.0 ? 0.0 : fr;
    if (c1 == 0.0 || f == 0.0) return p == 1.0 ? hydrostatic(holdup, width) * c1 : 0.0;
    return hydrostatic(holdup, width) * c1 * p * std::pow(f, p - 1.0);
  }
  /// The load ratio relative to hydrostatic, lambda / lambda_h = c0 + c1 Fr^p (what is fitted).
  double relative(double fr) const noexcept {
    const double f = fr < 0.0 ? 0.0 : fr;
    return c0 + c1 * std::pow(f, p);
  }
};

/// Side-wall load from the weight's first moment (docs/calibration.md, "Wall load, expansion
/// route", eqs. (W1)-(W3)): the walls carry K times the hydrostatic moment, lambda = 2 K z_cm / W
/// (W1), and the flow's centre of mass rises above the dense column's H/(2 phi) by its
/// fluctuation energy, z_cm = H/(2 phi) + a V_L^2 / (g cos theta) (W2). Two constants, K and a.
struct WallLoadExpansion {
  double k = 1.0;   // wall-normal to hydrostatic vertical stress, integrated over the depth
  double a = 0.0;   // rise of z_cm per unit V_L^2 / (g cos theta)
  double phi = 0.6; // packing fraction of the dense column
  double z_cm(double holdup, double velocity, double theta) const noexcept {
    return holdup / (2.0 * phi) + a * velocity * velocity / std::cos(theta); // (W2)
  }
  double operator()(double holdup, double width, double velocity, double theta) const noexcept {
    return 2.0 * k * z_cm(holdup, velocity, theta) / width; // (W1)
  }
  /// The same law in WallLoad's form (W3): Fr^2 = V_L^2 / (g H cos theta) makes
  /// lambda = H/(phi W) (K + 2 phi K a Fr^2), i.e. c0 = K, c1 = 2 phi K a, p = 2.
  WallLoad as_power() const noexcept {
    WallLoad w;
    w.phi = phi;
    w.c0 = k;
    w.c1 = 2.0 * phi * k * a;
    w.p = 2.0;
    return w;
  }
};

} // namespace chute::laws
