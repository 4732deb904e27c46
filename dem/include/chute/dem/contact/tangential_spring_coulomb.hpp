#pragma once
// Tangential force: linear spring with history plus dashpot, capped by Coulomb friction
// (Cundall & Strack 1979; LAMMPS gran/hooke/history conventions):
//   xi  <- xi projected into the current tangent plane, magnitude kept (the contact rotates)
//   xi  += v_t dt
//   F_t  = -k_t xi - m_eff gamma_t v_t
//   if |F_t| > mu |F_n|:  F_t <- mu |F_n| F_t/|F_t|  and the spring is reset so that
//                         -k_t xi - m_eff gamma_t v_t = F_t (the spring holds what friction
//                         allows).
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
  /// Branch-free (selects, every operand computed) so the force loop can evaluate several
  /// contacts in one vector instruction; the arithmetic is that of the plain form
  ///   if |xi| > 0: xi -= (xi.n) n; if |xi| > 0 still: xi *= sqrt(before/after).
  CHUTE_INLINE static void rotate_into_plane(Vec3& xi, const Vec3& n) noexcept {
    const double before = norm2(xi);
    const Vec3 proj = xi - dot(xi, n) * n;
    const double after = norm2(proj);
    const bool rescale = after > 0.0;
    const double s = std::sqrt(before / (rescale ? after : 1.0));
    const Vec3 rotated{rescale ? proj.x * s : proj.x, rescale ? proj.y * s : proj.y,
                       rescale ? proj.z * s : proj.z};
    const bool any = before != 0.0;
    xi = Vec3{any ? rotated.x : xi.x, any ? rotated.y : xi.y, any ? rotated.z : xi.z};
  }

  /// Tangential force on body i. `diss` (may be null) accumulates the energy dissipated this step.
  /// Branch-free like rotate_into_plane: the slip branch is computed always and selected.
  CHUTE_INLINE Vec3 force(const Vec3& n, const Vec3& vt, double fn_abs, double m_eff, double dt,
                          Vec3* xi_ptr, double* diss) const noexcept {
    Vec3& xi = *xi_ptr;
    rotate_into_plane(xi, n);
    xi += dt * vt;
    const Vec3 damping = (m_eff * gamma_t) * vt;
    const Vec3 ft_trial = -kt * xi - damping;
    const double ft2 = norm2(ft_trial);
    const double cap = mu * fn_abs;
    const bool slip = ft2 > cap * cap; // then ft2 > 0
    const double trial_energy = diss ? 0.5 * kt * norm2(xi) : 0.0;
    const Vec3 ft_slip = (cap / std::sqrt(slip ? ft2 : 1.0)) * ft_trial;
    const Vec3 ft{slip ? ft_slip.x : ft_trial.x, slip ? ft_slip.y : ft_trial.y,
                  slip ? ft_slip.z : ft_trial.z};
    const bool reset = slip & (kt > 0.0); // a spring of zero stiffness keeps its (unused) value
    const Vec3 xi_slip = (-1.0 / kt) * (ft_slip + damping);
    xi = Vec3{reset ? xi_slip.x : xi.x, reset ? xi_slip.y : xi.y, reset ? xi_slip.z : xi.z};
    if (diss) {
      const double slip_loss = trial_energy - 0.5 * kt * norm2(xi);
      *diss += slip ? slip_loss : 0.0;
      // Work of the non-elastic part of F_t on the relative tangential motion.
      *diss -= dt * dot(ft + kt * xi, vt);
    }
    return ft;
  }
  CHUTE_INLINE double elastic_energy(const Vec3& xi) const noexcept { return 0.5 * kt * norm2(xi); }
};

} // namespace chute::dem
