// Contact constants from restitution and friction (linear spring-dashpot, LAMMPS conventions).
#include "chute/dem/contact/coefficients.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <iomanip>
#include <sstream>

#include "chute/common/error.hpp"
#include "chute/dem/collide.hpp"
#include "chute/dem/units.hpp"

namespace chute::dem {

double reduced_mass(ContactType type) noexcept {
  return type == ContactType::GrainGrain ? 0.5 : 1.0; // m_i m_j/(m_i + m_j); wall mass -> inf
}

double gamma_n_from_restitution(double kn, double m_eff, double e) {
  // Damped oscillator delta'' + gamma_n delta' + (k_n/m_eff) delta = 0 over half a period:
  // e = exp(-gamma_n t_c / 2), t_c = pi / omega, omega^2 = k_n/m_eff - gamma_n^2/4.
  if (e >= 1.0) return 0.0;
  const double omega0 = std::sqrt(kn / m_eff);
  const double l = std::log(e) / kPi;
  const double omega = omega0 / std::sqrt(1.0 + l * l);
  return -2.0 * omega * std::log(e) / kPi;
}

double collision_time(double kn, double gamma_n, double m_eff) {
  const double w2 = kn / m_eff - 0.25 * gamma_n * gamma_n;
  return w2 > 0 ? kPi / std::sqrt(w2) : std::numeric_limits<double>::infinity();
}

double kt_from_tangential_restitution(double beta0, double t_c, double m_eff, double gamma_t) {
  // Sticking contact point: m_t s'' = -k_t s - m_eff gamma_t s', m_t = m_eff K/(1+K), K = 2/5
  // (both spheres spin; a wall does not, but its inverse mass and inertia are zero).
  const double m_t = m_eff * kInertiaFactor / (1.0 + kInertiaFactor);
  if (beta0 <= -1.0) return 0.0;
  const double a = 0.5 * m_eff * gamma_t / m_t; // decay rate of the tangential oscillation
  // velocity ratio after time t_c for spring k: s'(t)/s'(0) = e^{-a t}(cos wt - (a/w) sin wt)
  auto ratio = [&](double k) {
    const double w2 = k / m_t - a * a;
    if (w2 <= 0) return std::exp(-a * t_c); // overdamped: no reversal in this branch
    const double w = std::sqrt(w2);
    return std::exp(-a * t_c) * (std::cos(w * t_c) - a / w * std::sin(w * t_c));
  };
  // -ratio increases with k on the lowest branch (w t_c from 0 to pi): bisection.
  double lo = m_t * a * a, hi = m_t * (kPi * kPi / (t_c * t_c) + a * a);
  if (-ratio(hi) < beta0) return hi; // beta0 above what one half-swing can give: cap at w t_c = pi
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    (-ratio(mid) < beta0 ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

namespace {

constexpr int kPhases = 8; // contact onsets spread over one step, averaged

double mean_over_phases(const std::function<double(double)>& f) {
  double s = 0;
  for (int k = 0; k < kPhases; ++k) s += f((k + 0.5) / kPhases);
  return s / kPhases;
}

// Secant iteration on a monotone function of one parameter, kept >= lower.
double solve_monotone(const std::function<double(double)>& f, double target, double x0,
                      double lower) {
  double x1 = x0 > 0 ? x0 * 1.02 : 1e-3;
  double f0 = f(x0) - target, f1 = f(x1) - target;
  for (int it = 0; it < 60 && std::fabs(f1) > 1e-12; ++it) {
    if (f1 == f0) break;
    double x2 = x1 - f1 * (x1 - x0) / (f1 - f0);
    if (x2 < lower) x2 = lower;
    x0 = x1, f0 = f1;
    x1 = x2, f1 = f(x1) - target;
    if (x1 == lower && x0 == lower) break;
  }
  return x1;
}

ContactCoefficients derive_one(const Scene& s, ContactType type) {
  const ContactTypeSpec& spec = type == ContactType::GrainGrain ? s.grain : s.wall;
  const std::string sec = type == ContactType::GrainGrain ? "grain" : "wall";
  ContactCoefficients c;
  c.m_eff = reduced_mass(type);
  c.kn = type == ContactType::GrainGrain ? s.stiffness : s.wall_stiffness.value_or(s.stiffness);
  c.mu = spec.friction;
  c.limit_damping = s.limit_damping;
  c.e_target = spec.restitution;
  c.beta_target = spec.tangential_restitution;
  if (spec.gamma_n) {
    c.gamma_n = *spec.gamma_n;
    c.normal_source = "expert gamma_n";
    const double critical = 2.0 * std::sqrt(c.kn / c.m_eff);
    if (c.gamma_n >= critical)
      throw InputError(out_of_range_message(sec + ".gamma_n", std::to_string(c.gamma_n),
                                            "[0, " + std::to_string(critical) +
                                                ") (underdamped: gamma_n < 2 sqrt(k_n/m_eff))"));
  } else {
    c.gamma_n = gamma_n_from_restitution(c.kn, c.m_eff, c.e_target);
    c.normal_source = "restitution";
  }
  c.t_c = collision_time(c.kn, c.gamma_n, c.m_eff);
  c.gamma_t = spec.gamma_t.value_or(0.0);
  if (spec.kt_over_kn) {
    c.kt = *spec.kt_over_kn * c.kn;
    c.tangential_source = "expert kt_over_kn";
  } else {
    c.kt = kt_from_tangential_restitution(c.beta_target, c.t_c, c.m_eff, c.gamma_t);
    c.tangential_source = "beta_0";
  }
  return c;
}

void calibrate(ContactCoefficients& c, ContactType type, double dt, bool tune) {
  auto measure_e = [&](double gamma) {
    ContactCoefficients t = c;
    t.gamma_n = gamma;
    t.mu = 0.0;
    return mean_over_phases(
        [&](double ph) { return simulate_impact(t, type, 1.0, 0.0, dt, ph).restitution; });
  };
  if (tune && c.normal_source == "restitution" && c.e_target < 1.0) {
    c.gamma_n = solve_monotone(measure_e, c.e_target, c.gamma_n, 0.0);
    c.normal_source = "restitution+discrete";
    c.t_c = collision_time(c.kn, c.gamma_n, c.m_eff);
  }
  c.e_measured = measure_e(c.gamma_n);
  // Sticking limit: a tiny tangential-to-normal ratio and friction that never caps.
  constexpr double kPsi = 0.02;
  auto measure_beta = [&](double kt) {
    ContactCoefficients t = c;
    t.kt = kt;
    t.mu = 1e12;
    return mean_over_phases([&](double ph) {
      return simulate_impact(t, type, 1.0, std::atan(kPsi), dt, ph).tangential_restitution;
    });
  };
  if (tune && c.tangential_source == "beta_0" && c.kt > 0.0) {
    c.kt = solve_monotone(measure_beta, c.beta_target, c.kt, 0.0);
    c.tangential_source = "beta_0+discrete";
  }
  c.beta_measured = measure_beta(c.kt);
  // The secant iteration stops after 60 steps or at a flat spot: a target the discrete contact
  // cannot reach (at this dt, with this damping) is refused, not passed on silently.
  const std::string sec = type == ContactType::GrainGrain ? "grain" : "wall";
  const auto check = [&](const char* key, double target, double measured, const char* param,
                         double value) {
    if (std::fabs(measured - target) <= kCalibrationTolerance) return;
    std::ostringstream v, why;
    v << std::setprecision(10) << target;
    why << "a target the discrete contact reaches within " << kCalibrationTolerance
        << "; the calibration ended at " << std::setprecision(10) << measured << " (" << param
        << " = " << value << ", dt = " << dt
        << "); change the target or the time step, or set contact.calibrate_discrete = false";
    throw InputError(out_of_range_message(sec + "." + key, v.str(), why.str()));
  };
  if (c.normal_source == "restitution+discrete")
    check("restitution", c.e_target, c.e_measured, "gamma_n", c.gamma_n);
  if (c.tangential_source == "beta_0+discrete")
    check("tangential_restitution", c.beta_target, c.beta_measured, "k_t", c.kt);
}

} // namespace

DerivedContacts derive_contacts(const Scene& s) {
  DerivedContacts d;
  d.grain = derive_one(s, ContactType::GrainGrain);
  d.wall = derive_one(s, ContactType::GrainWall);
  const double tc_min = std::min(d.grain.t_c, d.wall.t_c);
  if (s.dt) {
    d.dt = *s.dt;
    d.dt_source = "contact.dt";
    if (d.dt > tc_min / 5.0)
      throw InputError(out_of_range_message("contact.dt", std::to_string(d.dt),
                                            "(0, t_c,min/5 = " + std::to_string(tc_min / 5.0) +
                                                "] (stability and accuracy of the contacts)"));
  } else {
    d.dt = tc_min / s.steps_per_collision;
    d.dt_source = "t_c,min / steps_per_collision";
  }
  calibrate(d.grain, ContactType::GrainGrain, d.dt, s.calibrate_discrete);
  calibrate(d.wall, ContactType::GrainWall, d.dt, s.calibrate_discrete);
  return d;
}

} // namespace chute::dem
