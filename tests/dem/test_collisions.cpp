// Binary impacts against closed forms: restitution of the linear spring-dashpot and Walton's
// three-parameter model of oblique impacts (Walton 1993; Schwager & Poeschel, PRE 77, 011304).
#include <catch2/catch.hpp>
#include <cmath>

#include "chute/dem/collide.hpp"
#include "chute/dem/units.hpp"
#include "test_helpers.hpp"

using namespace chute;
using dem::ContactType;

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
        CHECK(std::fabs(r.tangential_restitution - r.walton_beta) < 0.03);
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
