// Isolated binary impacts with the engine's integrator and contact law (Walton 1993 for the
// reference model). Geometry: body j below body i, contact normal n = +z (from j to i), the
// impact velocity in the x-z plane.
#include "chute/dem/collide.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "chute/dem/units.hpp"

namespace chute::dem {

double walton_beta(double psi, double e, double mu, double beta0) noexcept {
  if (psi <= 0.0) return beta0;
  const double sliding = -1.0 + mu * (1.0 + e) * (1.0 + 1.0 / kInertiaFactor) / psi;
  return std::min(beta0, sliding);
}

double walton_psi_star(double e, double mu, double beta0) noexcept {
  return mu * (1.0 + e) * (1.0 + 1.0 / kInertiaFactor) / (1.0 + beta0);
}

namespace {
struct Body {
  Vec3 x, v, w, f, t;
  double m = 1.0, inv_m = 1.0, inv_i = 1.0 / (kInertiaFactor * 0.25), r = 0.5;
};

double kinetic(const Body& b) {
  return 0.5 * b.m * norm2(b.v) + 0.5 * (1.0 / b.inv_i) * norm2(b.w);
}
} // namespace

ImpactResult simulate_impact(const ContactCoefficients& c, ContactType type, double speed,
                             double angle, double dt, double phase) {
  const bool wall = type == ContactType::GrainWall;
  const ContactLaw<TangentialSpringCoulomb> law{c.normal(), c.tangential()};
  const Vec3 n{0, 0, 1};
  const double vn0 = speed * std::cos(angle), vt0 = speed * std::sin(angle);
  Body bi, bj;
  const double gap = vn0 * dt * (2.0 + phase);
  if (wall) {
    bi.x = {0, 0, bi.r + gap};
    bi.v = {vt0, 0, -vn0};
  } else {
    bi.x = {0, 0, bi.r + bj.r + gap};
    bi.v = {0.5 * vt0, 0, -0.5 * vn0};
    bj.v = -bi.v;
  }
  Vec3 xi{};
  ImpactResult out;
  out.psi = vn0 > 0 ? vt0 / vn0 : std::numeric_limits<double>::infinity();
  out.energy_in = kinetic(bi) + (wall ? 0.0 : kinetic(bj));
  double elastic = 0.0;
  auto forces = [&] {
    bi.f = bi.t = bj.f = bj.t = Vec3{};
    const double delta = wall ? bi.r - bi.x.z : bi.r + bj.r - (bi.x.z - bj.x.z);
    elastic = 0.0;
    if (delta <= 0.0) {
      xi = Vec3{};
      return false;
    }
    const double rw = wall ? 0.0 : bj.r; // R_wall omega_wall = 0
    const Vec3 v_rel = bi.v - (wall ? Vec3{} : bj.v) - cross(bi.r * bi.w + rw * bj.w, n);
    const ContactForce cf = law.evaluate(n, delta, v_rel, c.m_eff, dt, &xi, nullptr);
    bi.f = cf.total;
    bi.t = -bi.r * cross(n, cf.tangential);
    bj.f = -cf.total;
    bj.t = -bj.r * cross(n, cf.tangential);
    elastic = law.normal.elastic_energy(delta) + law.tangential.elastic_energy(xi);
    return true;
  };
  forces();
  bool started = false;
  double max_ratio = 1.0;
  for (int step = 0; step < 10'000'000; ++step) {
    for (Body* b : {&bi, &bj}) { // velocity Verlet, half-step kicks, spin included
      b->v += (0.5 * dt * b->inv_m) * b->f;
      b->w += (0.5 * dt * b->inv_i) * b->t;
      b->x += dt * b->v;
    }
    const bool touching = forces();
    for (Body* b : {&bi, &bj}) {
      b->v += (0.5 * dt * b->inv_m) * b->f;
      b->w += (0.5 * dt * b->inv_i) * b->t;
    }
    if (wall) bj = Body{}; // the wall does not move
    const double e_now = kinetic(bi) + (wall ? 0.0 : kinetic(bj)) + elastic;
    max_ratio = std::max(max_ratio, e_now / out.energy_in);
    out.steps = step + 1;
    started = started || touching;
    if (started && !touching) break;
  }
  const double rw = wall ? 0.0 : bj.r;
  const Vec3 v_rel = bi.v - bj.v - cross(bi.r * bi.w + rw * bj.w, n);
  out.restitution = vn0 > 0 ? v_rel.z / vn0 : std::numeric_limits<double>::quiet_NaN();
  out.tangential_restitution = vt0 > 0 ? -v_rel.x / vt0 : std::numeric_limits<double>::quiet_NaN();
  out.walton_beta = walton_beta(out.psi, c.e_target, c.mu, c.beta_target);
  out.psi_star = walton_psi_star(c.e_target, c.mu, c.beta_target);
  out.spin_i = bi.w.y;
  out.spin_j = wall ? 0.0 : bj.w.y;
  out.energy_out = kinetic(bi) + (wall ? 0.0 : kinetic(bj));
  out.max_energy_ratio = max_ratio;
  return out;
}

} // namespace chute::dem
