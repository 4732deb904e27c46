#pragma once
// Tangential force: linear spring with history plus dashpot, capped by Coulomb friction
// (Cundall & Strack 1979; LAMMPS gran/hooke/history conventions):
//   xi  <- xi projected into the current tangent plane, magnitude kept (the contact rotates)
//   xi  += v_t dt
//   F_t  = -k_t xi - m_eff gamma_t v_t
//   if |F_t| > mu |F_n|:  F_t <- mu |F_n| F_t/|F_t|  and the spring is reset so that
//                         -k_t xi - m_eff gamma_t v_t = F_t (the spring holds what friction allows).
// |F_n| is the full normal force, damping included (as LAMMPS; LIGGGHTS caps the spring part only).
#include <cmath>

#include "chute/dem/vec3.hpp"

namespace chute::dem {

struct TangentialSpringCoulomb {
  static constexpr bool kHasHistory = true;
  static constexpr bool kHasTorque = true;
  static constexpr const char* kName = "spring_coulomb";

  double kt = 0.0;      ///< tangential spring constant
  double gamma_t = 0.0; ///< tangential damping rate, force = m_eff gamma_t v_t
  double mu = 0.0;      ///< Coulomb friction coefficient

  /// Keeps the history vector in the tangent plane of the (rotated) contact normal n with its
  /// magnitude unchanged, so a rotating contact neither gains nor loses spring energy.
  static void rotate_into_plane(Vec3& xi, const Vec3& n) noexcept {
    const double before = norm2(xi);
    if (before == 0.0) return;
    xi -= dot(xi, n) * n;
    const double after = norm2(xi);
    if (after > 0.0) xi *= std::sqrt(before / after);
  }

  /// Tangential force on body i. `diss` (may be null) accumulates the energy dissipated this step.
  Vec3 force(const Vec3& n, const Vec3& vt, double fn_abs, double m_eff, double dt, Vec3* xi_ptr,
             double* diss) const noexcept {
    Vec3& xi = *xi_ptr;
    rotate_into_plane(xi, n);
    xi += dt * vt;
    const Vec3 damping = (m_eff * gamma_t) * vt;
    Vec3 ft = -kt * xi - damping;
    const double ft2 = norm2(ft);
    const double cap = mu * fn_abs;
    if (ft2 > cap * cap) {
      const double trial_energy = diss ? 0.5 * kt * norm2(xi) : 0.0;
      ft *= cap / std::sqrt(ft2);
      if (kt > 0.0) xi = (-1.0 / kt) * (ft + damping);
      if (diss) *diss += trial_energy - 0.5 * kt * norm2(xi);
    }
    // Work of the non-elastic part of F_t on the relative tangential motion.
    if (diss) *diss -= dt * dot(ft + kt * xi, vt);
    return ft;
  }
  double elastic_energy(const Vec3& xi) const noexcept { return 0.5 * kt * norm2(xi); }
};

} // namespace chute::dem
