#pragma once
// Normal force of the linear spring-dashpot (Cundall & Strack 1979; LAMMPS gran/hooke):
//   F_n = (k_n delta - m_eff gamma_n v_n) n,   v_n = v_rel . n  (negative while approaching).
// With limit_damping (the default, LAMMPS keyword `limit_damping`) the net normal force is
// clamped at zero: the dashpot never pulls the grains together, and the contact effectively ends
// when F_n reaches 0, before delta does. Besides being physical, this makes the end of the
// contact smooth in time, so the measured restitution no longer jumps with where the exit falls
// between two steps (+-1.8 % at e = 0.5, dt = t_c/50, without the clamp). The closed form
// e = exp(-gamma_n t_c/2) then no longer holds exactly; gamma_n is calibrated on simulated
// impacts (coefficients.cpp) so the measured restitution equals the target either way.
#include "chute/dem/vec3.hpp"

namespace chute::dem {

struct NormalSpringDashpot {
  double kn = 0.0;      ///< spring constant [m g / D]
  double gamma_n = 0.0; ///< damping rate [1/time], force = m_eff gamma_n v_n (LAMMPS convention)
  bool limit_damping = true;

  /// Signed normal force along n (positive pushes the bodies apart).
  CHUTE_INLINE constexpr double force(double delta, double vn, double m_eff) const noexcept {
    const double f = kn * delta - m_eff * gamma_n * vn;
    const bool clamp = limit_damping & (f < 0.0); // no short circuit: no branch in vector loops
    return clamp ? 0.0 : f;
  }
  CHUTE_INLINE constexpr double elastic_energy(double delta) const noexcept {
    return 0.5 * kn * delta * delta;
  }
  /// Power lost from the relative normal motion and the spring: -(F_n - k_n delta) v_n.
  CHUTE_INLINE constexpr double dissipation_rate(double delta, double vn,
                                                 double fn) const noexcept {
    return -(fn - kn * delta) * vn;
  }
};

} // namespace chute::dem
