#pragma once
// The one contact law, used for grain-grain pairs and for grain-wall contacts alike. A wall is a
// body of infinite radius and mass: its velocity and spin are zero, R_wall omega_wall = 0, and the
// reduced mass of the contact is the grain's own. So walls call exactly this code with their own
// coefficients; there is no second implementation.
//
// Geometry: n points from body j to body i, delta > 0 is the overlap, and
//   v_rel = v_i - v_j - (R_i omega_i + R_j omega_j) x n
// is the velocity of i's contact point relative to j's. Lever arms are the full radii
// (as LAMMPS gran/hooke/history and fix wall/gran), so both torques are -R n x F_t.
#include "chute/dem/contact/normal_spring_dashpot.hpp"
#include "chute/dem/contact/tangential_none.hpp"
#include "chute/dem/contact/tangential_spring_coulomb.hpp"

namespace chute::dem {

struct ContactForce {
  Vec3 total;      ///< force on body i
  Vec3 tangential; ///< its tangential part (for torques)
  double fn = 0.0; ///< signed normal force (positive repulsive)
};

template <class Tangential>
struct ContactLaw {
  NormalSpringDashpot normal;
  [[no_unique_address]] Tangential tangential;

  /// `xi` is the contact's tangential history (unused when Tangential has none); `diss`, when
  /// not null, accumulates dissipated energy (normal dashpot + tangential dashpot + slip).
  CHUTE_INLINE ContactForce evaluate(const Vec3& n, double delta, const Vec3& v_rel, double m_eff,
                                     double dt, Vec3* xi, double* diss) const noexcept {
    const double vn = dot(v_rel, n);
    const double fn = normal.force(delta, vn, m_eff);
    ContactForce out;
    out.fn = fn;
    out.total = fn * n;
    if (diss) *diss += dt * normal.dissipation_rate(delta, vn, fn);
    if constexpr (Tangential::kHasHistory) {
      const Vec3 vt = v_rel - vn * n;
      out.tangential = tangential.force(n, vt, std::fabs(fn), m_eff, dt, xi, diss);
      out.total += out.tangential;
    }
    return out;
  }
};

} // namespace chute::dem
