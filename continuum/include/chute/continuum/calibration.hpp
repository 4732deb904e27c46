#pragma once
/// @file
/// @brief The closures the continuum model is run with: read from a calibration file (TOML,
/// format in docs/calibration.md) or the built-in `paper` set. Any table the file lacks takes
/// its documented default, and `notes` says which.
#include <string>
#include <vector>

#include "chute/laws/closures.hpp"
#include "chute/laws/paper.hpp"

namespace chute::continuum {

/// Depth-averaged bulk rheology of the transverse model (docs/continuum.md, "Transverse model"):
/// a mu(I) law mu(I) = mu_s + (mu_2 - mu_s) I / (I + I0) (Jop, Forterre & Pouliquen 2006 form,
/// glass-bead constants as the default) regularised at zero shear rate by |s| -> sqrt(s^2 + eps^2).
/// Optional table [rheology] (mu_s, mu_2, i0, shear_rate_reg) in a calibration file.
struct Rheology {
  double mu_s = 0.38;
  double mu_2 = 0.64;
  double i0 = 0.279;
  double shear_rate_reg = 1e-3; // eps, in sqrt(g/D)
  double mu(double i) const noexcept { return mu_s + (mu_2 - mu_s) * i / (i + i0); }
  double d_di(double i) const noexcept { return (mu_2 - mu_s) * i0 / ((i + i0) * (i + i0)); }
};

/// The transverse model's shear-stress closure (docs/continuum.md, "Transverse model"):
/// mu_i: T = Pi mu(I) s / s_eps with the Rheology above (the default);
/// viscous: T = eta s with eta = H D (a sqrt(g H cos theta) + b |u|), a depth-integrated
/// effective viscosity measured from the DEM (docs/calibration.md, "Transverse viscosity").
/// Optional table [transverse_stress] (form, a, b) in a calibration file.
struct TransverseStress {
  enum class Form { mu_i, viscous };
  Form form = Form::mu_i;
  double a = 0.0; ///< dense part, multiplies H sqrt(g H cos theta)
  double b = 0.0; ///< kinetic part, multiplies H |u|
};
const char* to_string(TransverseStress::Form f) noexcept;

/// Fr_b = slope * g_b / sqrt(T_b) + intercept (paper, sec. 6). Carried for completeness; the
/// model does not resolve g_b or T_b, so predictions do not use it.
struct SlipLaw {
  double slope = chute::laws::paper::slip_slope;
  double intercept = chute::laws::paper::slip_intercept;
};

struct Calibration {
  std::string source = "paper"; // "paper" or the file path
  chute::laws::WallFriction friction_basal;
  chute::laws::WallFriction friction_wall;
  chute::laws::ScalingLaw scaling; // the paper's V_L law: a reference, not a model input
  chute::laws::BoundaryVelocity basal_velocity;
  chute::laws::WallVelocity wall_velocity; // linear ([boundary_velocity]) or [wall_velocity]
  SlipLaw slip;
  chute::laws::WallLoad wall_load;
  Rheology rheology;
  TransverseStress transverse_stress;
  /// One line per closure that took a default, e.g. "wall_load: absent; hydrostatic default ...".
  std::vector<std::string> notes;
};

/// The paper's published constants (docs/continuum.md, "Calibration input"), with the
/// hydrostatic wall load and the default rheology, which the paper does not give (noted).
Calibration paper_calibration();

/// Reads a calibration file. Throws chute::InputError naming the file, key, value and allowed
/// range for a missing file, a wrong format, a newer format version or a value out of range.
Calibration read_calibration(const std::string& path);

/// "paper" -> paper_calibration(), anything else -> read_calibration(spec).
Calibration load_calibration(const std::string& spec);

} // namespace chute::continuum
