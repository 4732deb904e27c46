#pragma once
// From the scene's physical coefficients (restitution, friction) to spring-dashpot constants,
// per contact type, and the time step. Conventions are LAMMPS gran/hooke/history:
//   F_n = k_n delta - m_eff gamma_n v_n,  F_t = -k_t xi - m_eff gamma_t v_t,  |F_t| <= mu |F_n|.
#include <string>

#include "chute/dem/contact/contact_law.hpp"
#include "chute/dem/scene.hpp"

namespace chute::dem {

enum class ContactType { GrainGrain, GrainWall };

/// Derived constants of one contact type and how they were obtained.
struct ContactCoefficients {
  double kn = 0, gamma_n = 0, kt = 0, gamma_t = 0, mu = 0;
  bool limit_damping = true; ///< clamp F_n >= 0 (no attractive dashpot force)
  double m_eff = 0;        ///< reduced mass: m/2 grain-grain, m grain-wall (wall mass infinite)
  double t_c = 0;          ///< duration of a head-on collision (damped half period)
  double e_target = 0, beta_target = 0;
  double e_measured = 0, beta_measured = 0; ///< with the integrator at the run's dt
  std::string normal_source;     ///< "restitution", "restitution+discrete" or "expert gamma_n"
  std::string tangential_source; ///< "beta_0", "beta_0+discrete" or "expert kt_over_kn"

  NormalSpringDashpot normal() const noexcept { return {kn, gamma_n, limit_damping}; }
  TangentialSpringCoulomb tangential() const noexcept { return {kt, gamma_t, mu}; }
};

struct DerivedContacts {
  ContactCoefficients grain, wall;
  double dt = 0;
  std::string dt_source; ///< "t_c,min / steps_per_collision" or "contact.dt"
};

/// Continuous-time closed forms (damped linear oscillator):
///   omega = omega_0 / sqrt(1 + (ln e / pi)^2),  gamma_n = -2 omega ln(e) / pi,  t_c = pi / omega.
double gamma_n_from_restitution(double kn, double m_eff, double e);
double collision_time(double kn, double gamma_n, double m_eff);
/// Tangential spring of a sticking impact: the contact point's tangential velocity is an
/// oscillator of mass m_t = m_eff K/(1+K) (K = 2/5); choose k_t so that after t_c it is -beta_0
/// times its impact value (lowest branch). gamma_t as given.
double kt_from_tangential_restitution(double beta0, double t_c, double m_eff, double gamma_t);

/// How far a tuned e_n or beta_0 may end from its target (absolute).
inline constexpr double kCalibrationTolerance = 1e-6;

/// Derives both contact types and dt; validates (underdamped, dt <= t_c,min / 5). With
/// scene.calibrate_discrete the damping and the tangential spring are tuned by simulating
/// isolated impacts with the run's own integrator and dt, so the measured e_n and beta_0 equal
/// the targets (the linear model's onset/exit between steps costs O(dt/t_c) otherwise); a tuned
/// target missed by more than kCalibrationTolerance is an InputError naming the key.
DerivedContacts derive_contacts(const Scene& scene);

/// The effective mass for a contact type in this project's units (m = 1).
double reduced_mass(ContactType type) noexcept;

} // namespace chute::dem
