#pragma once
#include "chute/common/json.hpp"
/// @file
/// @brief What a prediction is asked (Scene, options) and what it answers (Prediction).
#include <cmath>
#include <limits>
#include <ostream>
#include <string>
#include <vector>

namespace chute::continuum {

inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
inline constexpr double kPi = 3.14159265358979323846;
inline double deg(double rad) noexcept {
  return rad * 180.0 / kPi;
}
inline double rad(double degrees) noexcept {
  return degrees * kPi / 180.0;
}

/// One chute: holdup H (D), inclination theta (rad), gap W (D; NaN = periodic, no side walls).
struct Scene {
  double holdup = 6.0;
  double theta = 0.0;
  double width = 68.0;
  bool has_walls() const noexcept { return std::isfinite(width); }
};

/// Throws InputError naming the value and range: holdup in (0, 1e6], angle in (-90, 90) deg,
/// width in (0, 1e7] or periodic.
void validate(const Scene& scene);

enum class Status { steady, runaway, arrested };
const char* to_string(Status s) noexcept;

struct LumpedOptions {
  double rtol = 1e-9;          // CVODE relative tolerance
  double atol = 1e-11;         // CVODE absolute tolerance (velocity, sqrt(gD))
  double start_velocity = 0.0; // initial V_L: from rest by default
  double froude_cap = 1e8;     // Fr_L above which "no steady state" (runaway)
  long max_steps = 200000;
  bool find_limiting_angle = true; // on runaway (a grid computes it once per H instead)
};

struct TransverseOptions {
  int cells = 64; // N cells; N + 1 nodes including both walls
  double rtol = 1e-6;
  double atol = 1e-9;
  bool start_from_lumped = true; // initial u(y) = lumped V_L when the lumped model is steady
  // Mean Fr_L above which the integration reports runaway. Far above the DEM's steady flows
  // (Fr_b < 50); at larger u CVODE's error (rtol u) swamps the plug's velocity differences.
  double froude_cap = 500.0;
  double stop_velocity = 1e-3; // max u below max(this, eps W) counts as arrested
  double friction_reg = 1e-6;  // u_r of the sign regularisation u / sqrt(u^2 + u_r^2)
  long max_steps = 500000;
};

/// The answer. Velocities in sqrt(gD), angles in rad (JSON writes _deg). Quantities that do not
/// exist (wall terms without walls, a steady state in a runaway) are NaN and print as null.
struct Prediction {
  std::string model = "lumped"; // lumped | transverse
  Scene scene;
  Status status = Status::steady;
  double V_L = kNaN, V_b = kNaN, V_w = kNaN;
  double Fr_b = kNaN, Fr_w = kNaN;
  double mu_b = kNaN, mu_w = kNaN, lambda = kNaN;
  double relaxation_time = kNaN;  // 1 / |d(dV/dt)/dV| at the steady state
  double limiting_angle = kNaN;   // runaway limit for this H (rad), when computed
  double balance_residual = kNaN; // tan(theta) - mu_b - mu_w lambda at the reported state
  double V_L_cvode = kNaN;        // steady state from CVODE integration to equilibrium
  double V_L_kinsol = kNaN;       // steady state from KINSOL on the algebraic balance
  double t_end = kNaN;            // simulated time at which the integration stopped
  long steps = 0;                 // CVODE steps
  std::vector<double> y, vx_y;    // transverse profile (transverse model only)
  std::vector<std::string> notes;
};

/// JSON object of one prediction (keys: status, V_L, V_b, V_w, Fr_b, Fr_w, mu_b, mu_w, lambda,
/// relaxation_time, limiting_angle_deg when runaway, holdup, angle_deg, width, notes, ...).
void write_json(std::ostream& os, const Prediction& p, int indent = 0);
/// JSON helpers shared by the CLI (one definition for all parts: chute/common/json.hpp).
using chute::json_number;
using chute::json_string;

} // namespace chute::continuum
