#pragma once
// One isolated binary impact (grain-grain or grain-wall), integrated with the engine's velocity
// Verlet and the one contact law, and Walton's three-parameter model to compare with.
#include "chute/dem/contact/coefficients.hpp"

namespace chute::dem {

struct ImpactResult {
  double restitution = 0;            ///< -v_n'/v_n of the contact point
  double tangential_restitution = 0; ///< beta = -v_t'/v_t of the contact point
  double psi = 0;                    ///< |v_t|/|v_n| at impact (tan of the impact angle)
  double walton_beta = 0;            ///< Walton's prediction at this psi
  double psi_star = 0;               ///< Walton's stick/slip transition
  double spin_i = 0, spin_j = 0;     ///< omega_y after the impact (j: 0 for a wall)
  double energy_in = 0, energy_out = 0;
  double max_energy_ratio = 0; ///< max over the impact of (kinetic+elastic)/initial: never > 1
  int steps = 0;
};

/// Walton's model: beta = min(beta0, -1 + mu (1 + e)(1 + 1/K)/psi), K = 2/5 (Walton 1993).
double walton_beta(double psi, double e, double mu, double beta0) noexcept;
double walton_psi_star(double e, double mu, double beta0) noexcept;

/// Impact at relative speed `speed`, angle `angle` (radians, 0 = head-on) between the impact
/// velocity and the contact normal, no initial spin. `phase` in [0,1) sets where contact onset
/// falls between two steps.
ImpactResult simulate_impact(const ContactCoefficients& c, ContactType type, double speed,
                             double angle, double dt, double phase = 0.5);

} // namespace chute::dem
