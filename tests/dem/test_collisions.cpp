// Binary impacts against closed forms: restitution of the linear spring-dashpot and Walton's
// three-parameter model of oblique impacts (Walton 1993; Schwager & Poeschel, PRE 77, 011304).
#include <catch2/catch.hpp>
#include <cmath>

#include "chute/dem/collide.hpp"
#include "chute/dem/simulation.hpp"
#include "chute/dem/units.hpp"
#include "test_helpers.hpp"

using namespace chute;
using dem::ContactType;

namespace {
/// Largest |beta - beta_walton| the sliding branch (psi >= 3 psi*) may show: about twice the
/// worst measured over psi in [3, 40] psi* and every contact-onset phase, 2.8e-3 grain-wall at
/// 3 psi* (1.8e-4 grain-grain; below 1e-4 past 7 psi*), where some slip is still partial.
constexpr double kWaltonSliding = 0.006;

struct Outcome {
  double e = 0, beta = 0;
  int steps = 0;
};

/// The impact of dem::simulate_impact (same speed, angle, onset phase, no spin) run through the
/// production Simulation: two grains at mid-height of a walled box, or one grain against the
/// side wall y = 0. e and beta of the contact point, as collide measures them.
Outcome production_impact(const dem::Scene& s, const dem::DerivedContacts& d, ContactType type,
                          double speed, double angle, double phase) {
  const bool wall = type == ContactType::GrainWall;
  const double vn0 = speed * std::cos(angle), vt0 = speed * std::sin(angle);
  const double gap = vn0 * d.dt * (2.0 + phase); // collide's start
  dem::Particles p;
  dem::Vec3 n;
  if (wall) { // normal +y, tangential x: gravity (-z at theta = 0) is across both
    n = {0, 1, 0};
    p.add(0, {5, 0.5 + gap, 5}, 0.5, 1.0, {vt0, -vn0, 0});
  } else { // normal +z, tangential y; uniform gravity moves both grains alike
    n = {0, 0, 1};
    p.add(0, {5, 5, 6 + gap}, 0.5, 1.0, {0, 0.5 * vt0, -0.5 * vn0});
    p.add(1, {5, 5, 5}, 0.5, 1.0, {0, -0.5 * vt0, 0.5 * vn0});
  }
  dem::Simulation sim(s, d, p);
  auto touching = [&] {
    const auto& q = sim.particles();
    return wall ? q.x[0].y < q.r[0] : dem::norm(q.x[0] - q.x[1]) < q.r[0] + q.r[1];
  };
  Outcome out;
  for (bool started = false; out.steps < 100000;) {
    sim.step();
    ++out.steps;
    const bool t = touching();
    started = started || t;
    if (started && !t) break;
  }
  const auto& q = sim.particles();
  const std::size_t i = q.id[0] == 0 ? 0 : 1, j = 1 - i;
  dem::Vec3 v = q.v[i] - dem::cross(q.r[i] * q.w[i], n);
  if (!wall) v = v - q.v[j] - dem::cross(q.r[j] * q.w[j], n);
  const dem::Vec3 t_dir = wall ? dem::Vec3{1, 0, 0} : dem::Vec3{0, 1, 0};
  out.e = dem::dot(v, n) / vn0;
  out.beta = vt0 > 0 ? -dem::dot(v, t_dir) / vt0 : 0.0;
  return out;
}
} // namespace

TEST_CASE("head-on restitution equals the target, independent of impact speed", "[dem][collide][sanitize]") {
  // At dt = t_c/50 the dashpot's jump at contact onset costs O(gamma_n dt) depending on where
  // onset falls between steps (1.3 % at e = 0.5 grain-grain): strongly damped targets need a
  // finer step for 0.5 %, which is what steps_per_collision is for.
  const auto [e, spc] = GENERATE(table<double, int>(
      {{0.5, 200}, {0.7, 100}, {0.8, 50}, {0.9, 50}, {0.972, 50}, {0.99, 50}}));
  const auto s = test::scene({"grain.restitution=" + std::to_string(e),
                              "wall.restitution=" + std::to_string(e),
                              "contact.steps_per_collision=" + std::to_string(spc)});
  const auto d = dem::derive_contacts(s);
  for (auto type : {ContactType::GrainGrain, ContactType::GrainWall}) {
    const auto& c = type == ContactType::GrainGrain ? d.grain : d.wall;
    for (double speed : {0.01, 0.1, 1.0, 10.0, 30.0})
      for (double phase : {0.1, 0.5, 0.9}) {
        const auto r = dem::simulate_impact(c, type, speed, 0.0, d.dt, phase);
        INFO("e = " << e << " speed " << speed << " phase " << phase << " type " << int(type));
        CHECK(std::fabs(r.restitution / e - 1.0) < 0.005);
        CHECK(r.energy_out <= r.energy_in);
      }
  }
}

TEST_CASE("discrete calibration makes the phase-averaged measured restitution exact",
          "[dem][collide][sanitize]") {
  const auto d = dem::derive_contacts(test::scene({}));
  CHECK(std::fabs(d.grain.e_measured - 0.972) < 1e-9);
  CHECK(std::fabs(d.wall.e_measured - 0.8) < 1e-9);
  CHECK(std::fabs(d.grain.beta_measured - 0.25) < 1e-9);
  CHECK(std::fabs(d.wall.beta_measured - 0.25) < 1e-9);
  // Without it and without the clamp, the closed form lands within the O(dt/t_c) error of
  // contact onset and exit (run-planning: -1.5e-3 at e = 0.8 in LAMMPS and LIGGGHTS).
  const auto raw = dem::derive_contacts(
      test::scene({"contact.calibrate_discrete=false", "contact.limit_damping=false"}));
  CHECK(std::fabs(raw.wall.e_measured - 0.8) < 3e-3);
  CHECK(std::fabs(raw.wall.e_measured - 0.8) > 1e-5);
  // The clamp (no attractive force) ends contacts earlier: the closed form over-predicts
  // dissipation, which the calibration corrects.
  const auto clamped = dem::derive_contacts(test::scene({"contact.calibrate_discrete=false"}));
  CHECK(clamped.wall.e_measured > 0.8 + 3e-3);
}

TEST_CASE("the linear model's restitution does not depend on speed (same dt, same phase)",
          "[dem][collide][sanitize]") {
  const auto d = dem::derive_contacts(test::scene({}));
  const double e1 = dem::simulate_impact(d.wall, ContactType::GrainWall, 0.1, 0, d.dt, 0.3).restitution;
  // Speed x 100 with dt fixed: the linear ODE scales exactly, only round-off differs.
  const double e2 = dem::simulate_impact(d.wall, ContactType::GrainWall, 10.0, 0, d.dt, 0.3).restitution;
  CHECK(std::fabs(e1 - e2) < 1e-12);
}

TEST_CASE("oblique impacts follow Walton's model at its limits; energy never increases",
          "[dem][collide][sanitize]") {
  const auto d = dem::derive_contacts(test::scene({}));
  for (auto type : {ContactType::GrainGrain, ContactType::GrainWall}) {
    const auto& c = type == ContactType::GrainGrain ? d.grain : d.wall;
    const double psi_star = dem::walton_psi_star(c.e_target, c.mu, c.beta_target);
    // Sticking limit psi -> 0: beta -> beta_0 (what k_t is calibrated on, per contact type).
    const auto stick = dem::simulate_impact(c, type, 1.0, std::atan(0.01), d.dt, 0.5);
    INFO("type " << int(type) << " beta(psi=0.01) = " << stick.tangential_restitution);
    CHECK(std::fabs(stick.tangential_restitution - c.beta_target) < 0.01);
    // The whole angle range, grazing included.
    for (double a_deg = 0.5; a_deg < 89.95; a_deg += 0.5) {
      const auto r = dem::simulate_impact(c, type, 1.0, dem::deg_to_rad(a_deg), d.dt, 0.37);
      INFO("angle " << a_deg);
      CHECK(r.energy_out <= r.energy_in * (1 + 1e-12));
      CHECK(r.max_energy_ratio <= 1.0 + 1e-9);
      CHECK(r.tangential_restitution >= -1.0 - 1e-9);
      CHECK(r.tangential_restitution <= 1.0 + 1e-9);
    }
    if (type == ContactType::GrainWall) { // the normal stays fixed: Walton's sliding branch holds
      for (double psi = 3 * psi_star; psi < 40 * psi_star; psi *= 1.3) {
        const auto r = dem::simulate_impact(c, type, 1.0, std::atan(psi), d.dt, 0.5);
        INFO("psi = " << psi << " beta = " << r.tangential_restitution << " walton " << r.walton_beta);
        CHECK(std::fabs(r.tangential_restitution - r.walton_beta) < kWaltonSliding);
      }
    }
  }
}

TEST_CASE("grain-grain and grain-wall coefficients differ: each has its own collision time",
          "[dem][collide][sanitize]") {
  const auto d = dem::derive_contacts(test::scene({}));
  // t_c = pi / sqrt(k_n/m_eff - gamma_n^2/4): m_eff = 1/2 grain-grain, 1 grain-wall.
  CHECK(d.grain.m_eff == 0.5);
  CHECK(d.wall.m_eff == 1.0);
  CHECK(d.wall.t_c > d.grain.t_c);
  CHECK(d.dt == Approx(std::min(d.grain.t_c, d.wall.t_c) / 50).epsilon(0.01));
  // The paper's setup: dt ~ 1e-4 at k_n = 2e5 (LAMMPS gives t_c/50 = 9.935e-5 for this scene).
  CHECK(d.dt == Approx(9.935e-5).epsilon(1e-3));
  CHECK(d.grain.kt != d.wall.kt);
}

TEST_CASE("impacts through the production Simulation give dem collide's and the closed forms' "
          "e_n and beta",
          "[dem][collide][sanitize]") {
  // Gravity cannot be switched off, so it is kept out of the measurement. Grain-grain: it moves
  // both grains alike and drops out of their relative motion (equal masses). Grain-wall: the
  // side wall's normal (y) and the impact's tangent (x) are both across gravity (-z): the normal
  // law never sees it (e exact), and it tilts the slip by at most g t / v_t < 1e-3 (t < 80 dt,
  // v_t > 1 in sliding), a second-order change of beta below 1e-6; sticking decouples exactly
  // (linear spring).
  //
  // What differs is geometry: collide keeps the pair's normal fixed, the engine turns it with
  // the grains' tangential travel during contact, by eps ~ speed t_c / D; hence grain-grain
  // beta within 3 eps and e within 3 psi eps (measured: 6.8e-5 and 2.6e-4 at eps = 5e-5).
  const auto s = test::scene({"geometry.length=10", "geometry.width=10", "geometry.holdup=0.01",
                              "geometry.angle_deg=0", "run.threads=1"});
  const auto d = dem::derive_contacts(s);
  for (auto type : {ContactType::GrainGrain, ContactType::GrainWall}) {
    const bool wall = type == ContactType::GrainWall;
    const auto& c = wall ? d.wall : d.grain;
    const double psi_star = dem::walton_psi_star(c.e_target, c.mu, c.beta_target);
    const double speed = wall ? 10.0 : 0.01;
    const double eps = speed * c.t_c; // D = 1
    // Onsets spread over a step as the calibration does (coefficients.cpp): beta_0 is
    // calibrated on their mean; a single onset may miss it by 0.03.
    constexpr int kPhases = 8;
    double stick_mean = 0;
    for (int k = 0; k < kPhases; ++k) {
      const double phase = (k + 0.5) / kPhases;
      INFO("type " << int(type) << " phase " << phase);
      // Head-on: no tangential travel, the two integrations agree to round-off, at any speed.
      for (double v : {speed, 1.0}) {
        const Outcome h = production_impact(s, d, type, v, 0.0, phase);
        const auto r = dem::simulate_impact(c, type, v, 0.0, d.dt, phase);
        INFO("head-on at " << v << ": e = " << h.e << ", collide " << r.restitution);
        CHECK(std::fabs(h.e - r.restitution) < 1e-9);
        CHECK(h.steps == r.steps);
        CHECK(std::fabs(h.e / c.e_target - 1.0) < 0.005); // the documented O(dt/t_c) band
      }
      // Oblique: sticking limit (beta -> beta_0) and deep in the sliding branch (Walton).
      for (double psi : {0.01, 5 * psi_star}) {
        const Outcome o = production_impact(s, d, type, speed, std::atan(psi), phase);
        const auto r = dem::simulate_impact(c, type, speed, std::atan(psi), d.dt, phase);
        INFO("psi = " << psi << ": e = " << o.e << ", collide " << r.restitution
                      << "; beta = " << o.beta << ", collide " << r.tangential_restitution
                      << ", Walton " << r.walton_beta);
        CHECK(std::fabs(o.e - r.restitution) < (wall ? 1e-12 : 3 * psi * eps));
        CHECK(std::fabs(o.beta - r.tangential_restitution) < (wall ? 1e-6 : 3 * eps));
        CHECK(std::fabs(o.e / c.e_target - 1.0) < 0.005);
        if (psi < psi_star)
          stick_mean += o.beta / kPhases;
        else
          CHECK(std::fabs(o.beta - r.walton_beta) < kWaltonSliding);
      }
    }
    INFO("type " << int(type) << ": beta at psi = 0.01, mean over onsets " << stick_mean);
    CHECK(std::fabs(stick_mean - c.beta_target) < 0.01);
  }
}
