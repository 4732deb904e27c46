// Lumped model: algebraic balance, CVODE vs KINSOL, closed-form runaway limit, hard cases,
// paper calibration against the paper's scaling law.
#include <catch2/catch.hpp>
#include <cmath>

#include "chute/common/error.hpp"
#include "chute/continuum/lumped.hpp"

using namespace chute::continuum;
using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;

namespace {
bool finite_state(const Prediction& p) {
  for (double v : {p.V_L, p.V_b, p.Fr_b, p.mu_b, p.lambda})
    if (!std::isfinite(v)) return false;
  return true;
}
// Hydrostatic wall load, mu saturating at mu_sat: no steady state once
// tan(theta) >= mu_sat (1 + H / (phi W)) (eq. 1 with Fr -> infinity).
double closed_form_limit(double h, double w) {
  return std::atan(0.593 * (1.0 + h / (0.6 * w)));
}
} // namespace

TEST_CASE("lumped steady state satisfies the algebraic balance to 1e-8", "[continuum][lumped]") {
  const Calibration c = paper_calibration();
  for (double h : {2.0, 4.0, 6.0, 9.0, 12.0, 30.0}) {
    for (double a : {15.0, 18.0, 22.0, 25.0, 27.0, 30.0, 32.0}) {
      const Scene s{h, rad(a), 68.0};
      const Prediction p = predict_lumped(c, s);
      if (p.status != Status::steady) continue;
      INFO("H " << h << " theta " << a);
      CHECK(std::abs(std::tan(s.theta) - p.mu_b - p.mu_w * p.lambda) <= 1e-8);
      CHECK(std::abs(p.balance_residual) <= 1e-8);
      // CVODE (integration to equilibrium from rest) and KINSOL (Newton on the balance) agree.
      CHECK_THAT(p.V_L_cvode, WithinRel(p.V_L_kinsol, 1e-6));
      CHECK(p.relaxation_time > 0.0);
      CHECK(std::isfinite(p.relaxation_time));
    }
  }
}

TEST_CASE("lumped analytic Jacobian matches finite differences", "[continuum][lumped]") {
  Calibration c = paper_calibration();
  c.wall_load.c1 = 0.3; // exercise the Fr-dependent wall load too
  c.wall_load.p = 1.5;
  c.basal_velocity.intercept = -0.5; // and a clamped region of mu(Fr < 0)
  const LumpedModel m(c, {6.0, rad(28.0), 68.0});
  for (double v : {0.7, 1.0, 5.0, 20.0, 80.0}) {
    const double dv = 1e-6 * v;
    const double fd = (m.rhs(v + dv) - m.rhs(v - dv)) / (2 * dv);
    CHECK_THAT(m.rhs_dv(v), WithinRel(fd, 1e-6));
  }
}

TEST_CASE("runaway limit: bisection matches the closed form for the hydrostatic load",
          "[continuum][lumped]") {
  const Calibration c = paper_calibration();
  for (double h : {4.0, 6.0, 12.0}) {
    const double lim = limiting_angle(c, {h, 0.0, 68.0});
    INFO("H " << h << " limit " << deg(lim) << " deg");
    // Fr capped at 1e8: the bisection limit sits within 1e-5 deg below the asymptote.
    CHECK_THAT(deg(lim), WithinAbs(deg(closed_form_limit(h, 68.0)), 1e-4));
  }
  // The "runs away above ~33 deg": H = 4 gives 33.1 deg, H = 12 gives 37.5 deg.
  CHECK_THAT(deg(limiting_angle(c, {4.0, 0.0, 68.0})), WithinAbs(33.07, 0.05));
  CHECK_THAT(deg(limiting_angle(c, {12.0, 0.0, 68.0})), WithinAbs(37.49, 0.05));
}

TEST_CASE("hard cases end with the right status and no NaN", "[continuum][lumped][hard]") {
  const Calibration c = paper_calibration();
  const double h = 6.0, w = 68.0;
  const double lim = closed_form_limit(h, w);

  SECTION("from rest: Fr = 0 is evaluated without dividing by zero") {
    const LumpedModel m(c, {h, rad(25.0), w});
    CHECK_THAT(m.friction(0.0), WithinRel(0.22 * (1.0 + h / (0.6 * w)), 1e-14));
    CHECK(std::isfinite(m.friction_dv(0.0)));
    const Prediction p = predict_lumped(c, {h, rad(25.0), w});
    CHECK(p.status == Status::steady);
    CHECK(p.steps > 0);
  }
  SECTION("just below the runaway limit: steady, large V") {
    const Prediction p = predict_lumped(c, {h, lim - rad(0.01), w});
    CHECK(p.status == Status::steady);
    CHECK(finite_state(p));
    CHECK(p.V_L > 1e3);
    CHECK(std::abs(p.balance_residual) <= 1e-8);
    CHECK_THAT(p.V_L_cvode, WithinRel(p.V_L_kinsol, 1e-6));
  }
  SECTION("just above the runaway limit: runaway, limit reported") {
    const Prediction p = predict_lumped(c, {h, lim + rad(0.01), w});
    CHECK(p.status == Status::runaway);
    CHECK_THAT(deg(p.limiting_angle), WithinAbs(deg(lim), 1e-4));
  }
  SECTION("60 deg runs away") {
    const Prediction p = predict_lumped(c, {h, rad(60.0), w});
    CHECK(p.status == Status::runaway);
    CHECK(std::isfinite(p.limiting_angle));
  }
  SECTION("below the friction at rest: arrested, also when started moving") {
    const Prediction p = predict_lumped(c, {h, rad(12.0), w});
    CHECK(p.status == Status::arrested);
    CHECK(p.V_L == 0.0);
    LumpedOptions o;
    o.start_velocity = 5.0;
    const Prediction q = predict_lumped(c, {h, rad(12.0), w}, o);
    CHECK(q.status == Status::arrested);
    CHECK(q.t_end > 0.0); // CVODE's root V = 0 stopped it
    CHECK(predict_lumped(c, {h, rad(-12.0), w}).status == Status::arrested);
  }
  SECTION("negative angles: the same flow towards -x") {
    const Prediction down = predict_lumped(c, {h, rad(-25.0), w});
    const Prediction up = predict_lumped(c, {h, rad(25.0), w});
    REQUIRE(down.status == Status::steady);
    CHECK_THAT(down.V_L, WithinRel(-up.V_L, 1e-12));
    CHECK_THAT(down.mu_b, WithinRel(up.mu_b, 1e-12));
  }
  SECTION("very small and very large H") {
    const Prediction small = predict_lumped(c, {1e-3, rad(25.0), w});
    CHECK(small.status == Status::steady);
    CHECK(finite_state(small));
    CHECK(std::abs(small.balance_residual) <= 1e-8);
    // H = 1e5 in W = 68: lambda ~ 2450, the walls hold everything below ~89.99 deg.
    const Prediction big = predict_lumped(c, {1e5, rad(25.0), w});
    CHECK(big.status == Status::arrested);
    const Prediction big_steep = predict_lumped(c, {200.0, rad(70.0), w});
    CHECK(big_steep.status == Status::steady);
    CHECK(finite_state(big_steep));
    CHECK(std::abs(big_steep.balance_residual) <= 1e-8);
  }
}

TEST_CASE("paper calibration: V_L near the paper's scaling law at 22-27 deg",
          "[continuum][lumped]") {
  const Calibration c = paper_calibration();
  double worst = 0.0;
  for (double h : {4.0, 6.0, 8.0, 10.0, 12.0}) {
    for (double a : {22.0, 23.0, 24.0, 25.0, 26.0, 27.0}) {
      const Prediction p = predict_lumped(c, {h, rad(a), 68.0});
      REQUIRE(p.status == Status::steady);
      const double law = c.scaling.velocity(h, rad(a));
      const double rel = std::abs(p.V_L - law) / law;
      worst = std::max(worst, rel);
      INFO("H " << h << " theta " << a << " model " << p.V_L << " law " << law);
      CHECK(rel <= 0.30);
    }
  }
  WARN("worst relative difference to the scaling law at 22-27 deg: " << worst);
  // and it runs away where the issue says: above ~33 deg for H = 4, every H by 38 deg
  CHECK(predict_lumped(c, {4.0, rad(33.5), 68.0}).status == Status::runaway);
  for (double h : {4.0, 6.0, 8.0, 10.0, 12.0})
    CHECK(predict_lumped(c, {h, rad(38.0), 68.0}).status == Status::runaway);
}

TEST_CASE("no side walls: wall terms dropped", "[continuum][lumped]") {
  const Calibration c = paper_calibration();
  const Scene s{6.0, rad(25.0), kNaN};
  const LumpedModel m(c, s);
  CHECK_FALSE(m.has_walls());
  const Prediction p = predict_lumped(c, s);
  REQUIRE(p.status == Status::steady);
  CHECK(p.lambda == 0.0);
  CHECK(std::isnan(p.mu_w));
  CHECK(std::isnan(p.V_w));
  CHECK(std::abs(std::tan(s.theta) - p.mu_b) <= 1e-8);
  // Only basal friction: the limit is atan(mu_sat).
  CHECK_THAT(deg(limiting_angle(c, s)), WithinAbs(deg(std::atan(0.593)), 1e-4));
}

TEST_CASE("a wall load growing with Fr never runs away", "[continuum][lumped]") {
  Calibration c = paper_calibration();
  c.wall_load.c1 = 0.5;
  c.wall_load.p = 1.0;
  const Prediction p = predict_lumped(c, {6.0, rad(50.0), 68.0});
  CHECK(p.status == Status::steady);
  CHECK(std::abs(p.balance_residual) <= 1e-8);
  CHECK(std::isnan(limiting_angle(c, {6.0, 0.0, 68.0})));
}

TEST_CASE("scene validation names the value and range", "[continuum][lumped]") {
  const Calibration c = paper_calibration();
  CHECK_THROWS_WITH(predict_lumped(c, {-1.0, rad(20.0), 68.0}),
                    Catch::Contains("holdup") && Catch::Contains("(0, 1e6]"));
  CHECK_THROWS_WITH(predict_lumped(c, {6.0, rad(95.0), 68.0}),
                    Catch::Contains("angle_deg") && Catch::Contains("(-90, 90)"));
  CHECK_THROWS_AS(predict_lumped(c, {6.0, rad(20.0), -3.0}), chute::InputError);
}

TEST_CASE("SUNDIALS failures are reported with their flag names", "[continuum][lumped]") {
  const Calibration c = paper_calibration();
  LumpedOptions o;
  o.max_steps = 3; // CVODE cannot reach the first output time
  CHECK_THROWS_WITH(predict_lumped(c, {6.0, rad(25.0), 68.0}, o),
                    Catch::Contains("CV_TOO_MUCH_WORK") && Catch::Contains("CVode"));
  o = {};
  o.rtol = -1.0; // rejected by CVodeSStolerances
  CHECK_THROWS_WITH(predict_lumped(c, {6.0, rad(25.0), 68.0}, o),
                    Catch::Contains("CVodeSStolerances") && Catch::Contains("CV_ILL_INPUT"));
}

TEST_CASE("saturating side-wall velocity: hand values, the lumped model's V_w and Jacobian",
          "[continuum][lumped][wall_velocity]") {
  // (V1) with r0 = 0.4, F1 = 20 at Fr_L = 10: s = 100/500 = 0.2, Fr_w = 10 (0.4 + 0.6 * 0.2)
  // = 5.2; d Fr_w/d Fr_L = 0.4 + 0.6 (10^4 + 3 * 100 * 400)/500^2 = 0.4 + 0.6 * 0.52 = 0.712.
  const chute::laws::SaturatingWallVelocity law{0.4, 20.0};
  CHECK_THAT(law.froude(10.0), WithinRel(5.2, 1e-14));
  CHECK_THAT(law.d_dfr(10.0), WithinRel(0.712, 1e-14));
  CHECK_THAT(law.froude(-10.0), WithinRel(-5.2, 1e-14)); // odd in Fr_L
  CHECK(law.froude(0.0) == 0.0);
  CHECK_THAT(law.froude(1e6) / 1e6, WithinAbs(1.0, 1e-6)); // the core's slip at high Fr
  // parameter derivatives (the fit's Jacobian): d/dr0 = Fr_L (1 - s) = 8,
  // d/dF1 = -2 (1 - r0) Fr_L^3 F1 / (Fr_L^2 + F1^2)^2 = -2 * 0.6 * 1000 * 20 / 250000 = -0.096
  CHECK_THAT(law.d_dr0(10.0), WithinRel(8.0, 1e-14));
  CHECK_THAT(law.d_df1(10.0), WithinRel(-0.096, 1e-14));

  Calibration c = paper_calibration();
  c.wall_velocity.form = chute::laws::WallVelocity::Form::froude_saturating;
  c.wall_velocity.saturating = law;
  c.wall_load.c1 = 0.02;
  c.wall_load.p = 1.5;
  const double h = 6.0, th = rad(35.0), sq = std::sqrt(h * std::cos(th));
  const LumpedModel m(c, {h, th, 68.0});
  const LumpedState s = m.state(10.0 * sq); // Fr_L = 10
  CHECK_THAT(s.Fr_w, WithinRel(5.2, 1e-13));
  CHECK_THAT(s.V_w, WithinRel(5.2 * sq, 1e-13));
  CHECK_THAT(c.wall_velocity(10.0 * sq, h, th), WithinRel(5.2 * sq, 1e-13));
  for (double v : {0.7, 5.0, 20.0, 80.0, 300.0}) {
    const double dv = 1e-6 * v;
    const double fd = (m.rhs(v + dv) - m.rhs(v - dv)) / (2 * dv);
    CHECK_THAT(m.rhs_dv(v), WithinRel(fd, 1e-6));
  }
  const Prediction p = predict_lumped(c, {h, th, 68.0});
  REQUIRE(p.status == Status::steady);
  CHECK_THAT(p.Fr_w, WithinRel(law.froude(p.V_L / sq), 1e-12));
  CHECK(std::abs(p.balance_residual) <= 1e-8);
}
