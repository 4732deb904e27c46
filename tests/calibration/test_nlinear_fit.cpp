// The GSL wrapper on NIST StRD certified problems (BoxBOD, Misra1a; both NIST starts), plus
// the analytic Jacobians and second directional derivatives of the laws against differences.
#include <catch2/catch.hpp>

#include <cmath>
#include <iostream>
#include <limits>
#include <vector>

#include "chute/calibration/fits.hpp"
#include "chute/calibration/nlinear_fit.hpp"
#include "chute/common/error.hpp"

using namespace chute::calibration;
using Catch::Matchers::WithinRel;

namespace {

// y = b1 (1 - exp(-b2 x)): the model of both BoxBOD and Misra1a.
class ExpRise final : public Residual {
public:
  ExpRise(std::vector<double> x, std::vector<double> y) : x_(std::move(x)), y_(std::move(y)) {}
  std::size_t n() const override { return x_.size(); }
  std::size_t p() const override { return 2; }
  std::vector<std::string> names() const override { return {"b1", "b2"}; }
  void evaluate(const double* b, double* f) const noexcept override {
    for (std::size_t i = 0; i < n(); ++i) f[i] = b[0] * (1.0 - std::exp(-b[1] * x_[i])) - y_[i];
  }
  void jacobian(const double* b, double* j) const noexcept override {
    for (std::size_t i = 0; i < n(); ++i) {
      const double e = std::exp(-b[1] * x_[i]);
      j[2 * i] = 1.0 - e;
      j[2 * i + 1] = b[0] * x_[i] * e;
    }
  }
  bool has_fvv() const override { return true; }
  void fvv(const double* b, const double* v, double* out) const noexcept override {
    for (std::size_t i = 0; i < n(); ++i) {
      const double e = std::exp(-b[1] * x_[i]);
      out[i] = 2.0 * v[0] * v[1] * x_[i] * e - v[1] * v[1] * b[0] * x_[i] * x_[i] * e;
    }
  }

private:
  std::vector<double> x_, y_;
};

struct Certified {
  double b1, b2, sd1, sd2, rss;
};

// With the default fallback every start must reach the certified values. Without it a single
// method may fail (plain LM from BoxBOD start 1 stops on the plateau b2 -> large), but then it
// must say so: never a usable-looking wrong answer.
void check_certified(const ExpRise& model, const std::vector<double>& start, const Certified& c,
                     Method method) {
  FitOptions o;
  o.method = method;
  o.fallback = false;
  const FitResult alone = NlinearFit(model, std::vector<double>(model.n(), 1.0), o).solve(start);
  if (!alone.ok()) {
    CHECK_FALSE(alone.problems.empty());
    std::cout << "[nist] " << to_string(method) << " alone from (" << start[0] << ", " << start[1]
              << ") reports: " << alone.problems.front() << "\n";
  } else {
    CHECK_THAT(alone.value("b1"), WithinRel(c.b1, 1e-7));
    CHECK_THAT(alone.value("b2"), WithinRel(c.b2, 1e-7));
  }
  o.fallback = true;
  NlinearFit fit(model, std::vector<double>(model.n(), 1.0), o); // unit weights, as NIST
  const FitResult r = fit.solve(start);
  INFO("start " << start[0] << ", " << start[1] << " method " << to_string(method) << ": "
                << r.reason);
  REQUIRE(r.converged);
  REQUIRE(r.identifiable);
  CHECK_THAT(r.value("b1"), WithinRel(c.b1, 1e-7));
  CHECK_THAT(r.value("b2"), WithinRel(c.b2, 1e-7));
  CHECK_THAT(r.chi2, WithinRel(c.rss, 1e-7));
  // NIST's standard deviations are sqrt(diag((J^T J)^-1) * RSS/dof): our chi2/dof scaling.
  CHECK_THAT(r.stderr_of("b1"), WithinRel(c.sd1, 1e-5));
  CHECK_THAT(r.stderr_of("b2"), WithinRel(c.sd2, 1e-5));
}

} // namespace

TEST_CASE("NIST StRD BoxBOD through the GSL wrapper, both starts", "[calibration][nist]") {
  const ExpRise boxbod({1, 2, 3, 5, 7, 10}, {109, 149, 149, 191, 213, 224});
  const Certified c{2.1380940889E+02, 5.4723748542E-01, 1.2354515176E+01, 1.0455993237E-01,
                    1.1680088766E+03};
  for (Method m : {Method::lm, Method::lm_accel}) {
    check_certified(boxbod, {1.0, 1.0}, c, m);    // NIST start 1
    check_certified(boxbod, {100.0, 0.75}, c, m); // NIST start 2
  }
}

TEST_CASE("NIST StRD Misra1a through the GSL wrapper, both starts", "[calibration][nist]") {
  const ExpRise misra({77.6, 114.9, 141.1, 190.8, 239.9, 289.0, 332.8, 378.4, 434.8, 477.3, 536.8,
                       593.1, 689.1, 760.0},
                      {10.07, 14.73, 17.94, 23.93, 29.61, 35.18, 40.02, 44.82, 50.76, 55.05, 61.01,
                       66.40, 75.47, 81.78});
  const Certified c{2.3894212918E+02, 5.5015643181E-04, 2.7070075241E+00, 7.2668688436E-06,
                    1.2455138894E-01};
  for (Method m : {Method::lm, Method::lm_accel}) {
    check_certified(misra, {500.0, 1e-4}, c, m); // NIST start 1
    check_certified(misra, {250.0, 5e-4}, c, m); // NIST start 2
  }
}

TEST_CASE("wrapper refuses inconsistent problems with InputError", "[calibration][nist]") {
  const ExpRise m({1, 2, 3}, {1, 2, 3});
  CHECK_THROWS_AS(NlinearFit(m, {1.0, 1.0}), chute::InputError);      // sigma count
  CHECK_THROWS_AS(NlinearFit(m, {1.0, 0.0, 1.0}), chute::InputError); // sigma <= 0
  CHECK_THROWS_AS(NlinearFit(m, {1.0, NAN, 1.0}), chute::InputError); // sigma NaN
  const ExpRise two({1, 2}, {1, 2});
  CHECK_THROWS_AS(NlinearFit(two, {1.0, 1.0}), chute::InputError); // n <= p
  NlinearFit ok(m, {1.0, 1.0, 1.0});
  CHECK_THROWS_AS(ok.solve({1.0}), chute::InputError);      // start size
  CHECK_THROWS_AS(ok.solve({1.0, NAN}), chute::InputError); // start NaN
}

TEST_CASE("analytic Jacobians and fvv of the laws agree with central differences",
          "[calibration][jacobian]") {
  std::vector<double> fr{0.1, 0.5, 2, 5, 11, 40}, mu{0.2, 0.25, 0.3, 0.4, 0.5, 0.55};
  for (double sat : {0.593, std::numeric_limits<double>::quiet_NaN()}) {
    FrictionResidual r(fr, mu, sat);
    std::vector<double> x =
        std::isnan(sat) ? std::vector<double>{0.21, 5.0, 0.6} : std::vector<double>{0.21, 5.0};
    std::vector<double> u(r.p());
    r.to_internal(x.data(), u.data());
    CHECK(jacobian_error(r, u) < 1e-6);
    // fvv against a second central difference along v
    std::vector<double> v(r.p(), 0.3), up = u, um = u, f0(r.n()), fp(r.n()), fm(r.n()), a(r.n());
    v[1] = -0.7;
    const double h = 1e-4;
    for (std::size_t j = 0; j < r.p(); ++j) {
      up[j] += h * v[j];
      um[j] -= h * v[j];
    }
    r.evaluate(u.data(), f0.data());
    r.evaluate(up.data(), fp.data());
    r.evaluate(um.data(), fm.data());
    r.fvv(u.data(), v.data(), a.data());
    for (std::size_t i = 0; i < r.n(); ++i)
      CHECK(std::abs((fp[i] - 2 * f0[i] + fm[i]) / (h * h) - a[i]) <
            1e-5 * std::max(1.0, std::abs(a[i])));
  }
  std::vector<ScalingPoint> pts;
  for (double h : {4.0, 8.0, 12.0})
    for (double t : {0.4, 0.6}) pts.push_back({h, t, 10.0, 1.0, ""});
  ScalingResidual s(pts);
  CHECK(jacobian_error(s, {0.2, -48.0, 147.0}) < 1e-6);
}
