// The lumped model's spin-up from rest: CVODE's root times against an independent quadrature of
// the same ODE, t(V) = integral_0^V dV' / f(V') (composite Simpson), and the series crossing.
#include <catch2/catch.hpp>

#include <cmath>

#include "chute/common/error.hpp"
#include "chute/continuum/calibration.hpp"
#include "chute/continuum/spin_up.hpp"

using namespace chute::continuum;

namespace {
double quadrature_time(const LumpedModel& m, double v_end, int n = 20000) {
  const double h = v_end / n;
  double sum = 1.0 / m.rhs(0.0) + 1.0 / m.rhs(v_end);
  for (int i = 1; i < n; ++i) sum += (i % 2 ? 4.0 : 2.0) / m.rhs(i * h);
  return sum * h / 3.0;
}
} // namespace

TEST_CASE("spin-up: root times match the quadrature of dt = dV / f(V)", "[continuum][spin_up]") {
  const Calibration c = paper_calibration();
  for (const Scene sc : {Scene{6.0, rad(22.0), 68.0}, Scene{4.0, rad(25.0), kNaN}}) {
    const LumpedModel m(c, sc);
    const SpinUp s = spin_up(m, {}, {0.5, 0.9}, {0.0, 10.0, 20.0});
    REQUIRE(s.status == Status::steady);
    CHECK(std::abs(m.balance(s.v_steady)) < 1e-8);
    for (size_t k = 0; k < 2; ++k) {
      INFO("H " << sc.holdup << ", f " << s.fractions[k]);
      CHECK_THAT(s.t_reach[k],
                 Catch::Matchers::WithinRel(quadrature_time(m, s.fractions[k] * s.v_steady), 1e-6));
    }
    REQUIRE(s.t.size() == 3);
    CHECK(s.t[0] == 0.0);
    CHECK(s.v[0] == 0.0);
    CHECK(s.v[1] > 0.0);
    CHECK(s.v[2] > s.v[1]); // from rest, V rises monotonically towards V*
    CHECK(s.v[2] < s.v_steady);
  }
}

TEST_CASE("spin-up: arrested and runaway scenes give no times; bad fractions refused",
          "[continuum][spin_up]") {
  const Calibration c = paper_calibration();
  const SpinUp a = spin_up(LumpedModel(c, {6.0, rad(5.0), 68.0}), {}, {0.5});
  CHECK(a.status == Status::arrested);
  CHECK(std::isnan(a.t_reach[0]));
  const SpinUp r = spin_up(LumpedModel(c, {6.0, rad(45.0), 68.0}), {}, {0.5});
  CHECK(r.status == Status::runaway);
  CHECK_THROWS_AS(spin_up(LumpedModel(c, {6.0, rad(22.0), 68.0}), {}, {1.0}), chute::InputError);
  CHECK_THROWS_AS(spin_up(LumpedModel(c, {6.0, rad(22.0), 68.0}), {}, {0.5}, {2.0, 1.0}),
                  chute::InputError);
}

TEST_CASE("first crossing of a sampled series", "[continuum][spin_up]") {
  const std::vector<double> t{0, 1, 2, 3}, v{0, 2, 4, 3};
  CHECK(first_crossing(t, v, 3.0) == Approx(1.5));
  CHECK(first_crossing(t, v, 0.0) == 0.0);
  CHECK(std::isnan(first_crossing(t, v, 5.0)));
}
