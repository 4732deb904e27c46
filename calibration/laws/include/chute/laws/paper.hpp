#pragma once
// The paper's published constants, each defined here once ("High-speed confined granular flows
// down inclines revisited", shared/paper). The laws' defaults (closures.hpp), the calibration's
// reports and the continuum model's `paper` set refer to these. Units D = m = g = 1.
namespace chute::laws::paper {

/// Wall friction mu(Fr) = mu_min + (mu_sat - mu_min) / (1 + Fr0/Fr), one law for the base and
/// the side walls (sec. 6, eq. "fit"); mu_sat is the grain-wall friction of the paper's DEM.
inline constexpr double mu_min = 0.22, fr0 = 5.46, mu_sat = 0.593;

/// V_L / sqrt(gD) = (H/D)^alpha (a + b sin theta) (sec. 3). The paper prints A = 147, B = -48;
/// as printed V_L falls with theta, so a and b take them swapped (docs/calibration.md, "The
/// fitted laws").
inline constexpr double alpha = 0.2, a = -48.0, b = 147.0;
inline constexpr double printed_a = b, printed_b = a;

/// V_b = V_w = V_L / H^alpha (eq. vbw_eq): slope 1, intercept 0.
inline constexpr double boundary_slope = 1.0, boundary_intercept = 0.0;

/// Basal slip Fr_b = 9.95 (g_b / sqrt(T_b) - 1.86) (sec. 6), as slope and intercept.
inline constexpr double slip_slope = 9.95, slip_offset = 1.86,
                        slip_intercept = -slip_slope * slip_offset;

} // namespace chute::laws::paper
