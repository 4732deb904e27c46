#pragma once
// Normal force of the linear spring-dashpot (Cundall & Strack 1979; LAMMPS gran/hooke):
//   F_n = (k_n delta - m_eff gamma_n v_n) n,   v_n = v_rel . n  (negative while approaching).
// The damping term is NOT clamped: near separation the net normal force may be slightly
// attractive. This keeps the closed-form restitution e = exp(-gamma_n t_c / 2) of the damped
// oscillator exact in continuous time and matches LAMMPS gran/hooke/history, so scenes can be
// compared with LAMMPS bit for bit in the physics. The contact ends when delta returns to 0.
namespace chute::dem {

struct NormalSpringDashpot {
  double kn = 0.0;      ///< spring constant [m g / D]
  double gamma_n = 0.0; ///< damping rate [1/time], force = m_eff gamma_n v_n (LAMMPS convention)

  /// Signed normal force along n (positive pushes the bodies apart).
  constexpr double force(double delta, double vn, double m_eff) const noexcept {
    return kn * delta - m_eff * gamma_n * vn;
  }
  constexpr double elastic_energy(double delta) const noexcept { return 0.5 * kn * delta * delta; }
  constexpr double dissipation_rate(double vn, double m_eff) const noexcept {
    return m_eff * gamma_n * vn * vn;
  }
};

} // namespace chute::dem
