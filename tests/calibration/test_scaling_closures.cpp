// V_L scaling, the straight-line closures (closed form vs GSL to 1e-10), slip and wall load.
#include <catch2/catch.hpp>

#include <gsl/gsl_fit.h>

#include <cmath>
#include <iostream>
#include <numbers>

#include "chute/calibration/fits.hpp"
#include "chute/common/error.hpp"
#include "synthetic.hpp"

using namespace chute::calibration;
using namespace chute::calibration::testing;
using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;

namespace {
constexpr double kDeg = std::numbers::pi / 180.0;
bool mentions(const FitResult& r, const std::string& word) {
  for (const auto& p : r.problems)
    if (p.find(word) != std::string::npos) return true;
  return false;
}
std::vector<ScalingPoint> scaling_points(const chute::laws::ScalingLaw& law,
                                         const std::vector<double>& hs,
                                         const std::vector<double>& th_deg, gsl_rng* rng) {
  std::vector<ScalingPoint> pts;
  for (double h : hs)
    for (double t : th_deg) {
      const double v = law.velocity(h, t * kDeg), e = 0.02 * std::abs(v) + 0.05;
      pts.push_back({h, t * kDeg, v + gsl_ran_gaussian(rng, e), e, ""});
    }
  return pts;
}
} // namespace

TEST_CASE("scaling: V_L = H^alpha (a + b sin theta) recovered within 2 sigma",
          "[calibration][scaling]") {
  chute::laws::ScalingLaw law; // paper: alpha 0.2, a -48, b 147
  for (unsigned long seed : {1ul, 2ul, 3ul}) {
    auto rng = make_rng(seed);
    const auto pts =
        scaling_points(law, {4, 6, 8, 10, 12}, {20, 25, 30, 35, 40, 45, 50}, rng.get());
    const FitResult r = fit_scaling(pts);
    INFO(r.reason);
    REQUIRE(r.ok());
    CHECK(std::abs(r.value("alpha") - law.alpha) < 2 * r.stderr_of("alpha"));
    CHECK(std::abs(r.value("a") - law.a) < 2 * r.stderr_of("a"));
    CHECK(std::abs(r.value("b") - law.b) < 2 * r.stderr_of("b"));
    if (seed == 1)
      std::cout << "[scaling recovery] alpha " << r.value("alpha") << " +- " << r.stderr_of("alpha")
                << ", a " << r.value("a") << " +- " << r.stderr_of("a") << ", b " << r.value("b")
                << " +- " << r.stderr_of("b") << ", chi2/dof " << r.chi2_dof << "\n";
    // alpha held fixed: a linear fit, alpha marked fixed
    ScalingOptions o;
    o.alpha = 0.2;
    const FitResult f = fit_scaling(pts, o);
    REQUIRE(f.ok());
    CHECK(f.param("alpha").fixed);
    CHECK(std::abs(f.value("b") - law.b) < 3 * f.stderr_of("b"));
  }
}

TEST_CASE("scaling: collinear sin(theta) or a single holdup is not identifiable",
          "[calibration][scaling][degenerate]") {
  chute::laws::ScalingLaw law;
  auto rng = make_rng(9);
  const FitResult one_angle = fit_scaling(scaling_points(law, {4, 6, 8, 10, 12}, {30}, rng.get()));
  CHECK_FALSE(one_angle.ok());
  CHECK(mentions(one_angle, "not identifiable"));
  const FitResult one_h = fit_scaling(scaling_points(law, {6}, {20, 30, 40, 50}, rng.get()));
  CHECK_FALSE(one_h.ok());
  CHECK(mentions(one_h, "not identifiable"));
  ScalingOptions o;
  o.alpha = 0.2;
  const FitResult fixed_one_angle =
      fit_scaling(scaling_points(law, {4, 8, 12}, {30}, rng.get()), o);
  CHECK_FALSE(fixed_one_angle.ok());
}

TEST_CASE("straight lines: closed form, GSL nlinear path and gsl_fit_wlinear agree to 1e-10",
          "[calibration][linear]") {
  auto rng = make_rng(3);
  for (int trial = 0; trial < 5; ++trial) {
    std::vector<double> x, y, s, w;
    for (int i = 0; i < 12; ++i) {
      const double xi = 2.0 + 3.7 * i + trial, si = 0.1 + 0.05 * i;
      x.push_back(xi);
      s.push_back(si);
      w.push_back(1 / (si * si));
      y.push_back(1.3 * xi - 4.0 + gsl_ran_gaussian(rng.get(), si));
    }
    const FitResult cf = fit_line(x, y, s, "line");
    FitOptions o;
    o.fallback = false;
    const FitResult gs = fit_line_gsl(x, y, s, "line", o);
    REQUIRE(cf.ok());
    REQUIRE(gs.ok());
    double c0, c1, c00, c01, c11, chi2;
    gsl_fit_wlinear(x.data(), 1, w.data(), 1, y.data(), 1, x.size(), &c0, &c1, &c00, &c01, &c11,
                    &chi2);
    const double scale = chi2 / (x.size() - 2); // gsl_fit_wlinear's covariance is unscaled
    for (const FitResult* r : {&cf, &gs}) {
      CHECK_THAT(r->value("slope"), WithinRel(c1, 1e-10));
      CHECK_THAT(r->value("intercept"), WithinRel(c0, 1e-10));
      CHECK_THAT(r->chi2, WithinRel(chi2, 1e-10));
      CHECK_THAT(r->stderr_of("slope"), WithinRel(std::sqrt(c11 * scale), 1e-10));
      CHECK_THAT(r->stderr_of("intercept"), WithinRel(std::sqrt(c00 * scale), 1e-10));
      CHECK_THAT(r->cov("slope", "intercept"), WithinRel(c01 * scale, 1e-10));
    }
    // closed form against the exact normal-equation formulas
    double S = 0, Sx = 0, Sy = 0, Sxx = 0, Sxy = 0;
    for (std::size_t i = 0; i < x.size(); ++i) {
      S += w[i];
      Sx += w[i] * x[i];
      Sy += w[i] * y[i];
      Sxx += w[i] * x[i] * x[i];
      Sxy += w[i] * x[i] * y[i];
    }
    const double d = S * Sxx - Sx * Sx;
    CHECK_THAT(cf.value("slope"), WithinRel((S * Sxy - Sx * Sy) / d, 1e-10));
    CHECK_THAT(cf.value("intercept"), WithinRel((Sxx * Sy - Sx * Sxy) / d, 1e-10));
  }
  // one x value: not identifiable
  const FitResult flat = fit_line({2, 2, 2, 2}, {1, 2, 3, 4}, {1, 1, 1, 1}, "flat");
  CHECK_FALSE(flat.ok());
  CHECK_THROWS_AS(fit_line({1, 2}, {1, 2}, {1, 1}, "two"), chute::InputError);
}

TEST_CASE("boundary velocities, slip and wall load recovered from synthetic runs",
          "[calibration][closures]") {
  Truth t;
  t.c1 = 0.1;
  t.p = 1.0;
  const auto runs = synthetic_runs(t, 42);
  std::vector<SkippedInput> skipped;
  const FitResult vb = fit_boundary_velocity(runs, Boundary::basal, t.scaling.alpha, skipped);
  const FitResult vw = fit_boundary_velocity(runs, Boundary::wall, t.scaling.alpha, skipped);
  REQUIRE(vb.ok());
  REQUIRE(vw.ok());
  CHECK(std::abs(vb.value("slope") - t.vb_slope) < 2.5 * vb.stderr_of("slope"));
  CHECK(std::abs(vb.value("intercept") - t.vb_intercept) < 2.5 * vb.stderr_of("intercept"));
  CHECK(std::abs(vw.value("slope") - t.vw_slope) < 2.5 * vw.stderr_of("slope"));
  // min_fr = 0: the paper's cut Fr_b >= 2 selects on the fitted variable and biases the
  // line (seen here at ~2.5 sigma), so recovery is checked without it and the cut separately.
  const FitResult slip = fit_slip(runs, 0.0, skipped);
  REQUIRE(slip.ok());
  const FitResult cut = fit_slip(runs, 2.0, skipped);
  CHECK(cut.n_points < slip.n_points);
  CHECK(cut.ok());
  CHECK(std::abs(slip.value("slope") - t.slip_slope) < 2.5 * slip.stderr_of("slope"));
  CHECK(std::abs(slip.value("intercept") - t.slip_intercept) < 2.5 * slip.stderr_of("intercept"));
  std::cout << "[closures] V_b slope " << vb.value("slope") << " +- " << vb.stderr_of("slope")
            << "; slip slope " << slip.value("slope") << " +- " << slip.stderr_of("slope")
            << " intercept " << slip.value("intercept") << " +- " << slip.stderr_of("intercept")
            << "\n";
  CHECK(skipped.empty());

  SECTION("wall load with a clear power: p free") {
    Truth t2 = t;
    t2.c1 = 0.05;
    t2.p = 1.5;
    t2.lambda_rel_sigma = 0.005;
    const auto r2 = synthetic_runs(t2, 43);
    std::vector<SkippedInput> sk;
    const FitResult wl = fit_wall_load(r2, WallLoadOptions{}, sk);
    REQUIRE(wl.ok());
    CHECK_FALSE(wl.param("p").fixed);
    CHECK(std::abs(wl.value("p") - 1.5) < 2.5 * wl.stderr_of("p"));
    CHECK(std::abs(wl.value("c0") - 1.0) < 2.5 * wl.stderr_of("c0"));
    std::cout << "[wall load, free p] c0 " << wl.value("c0") << " c1 " << wl.value("c1") << " p "
              << wl.value("p") << " +- " << wl.stderr_of("p") << "\n";
  }
  SECTION("wall load by the moment route: K from lambda and z_cm, the expansion from z_cm") {
    Truth t2 = t;
    t2.c0 = 0.8; // K
    t2.c1 = 0.04;
    t2.p = 1.5;
    const auto r2 = synthetic_runs(t2, 45);
    std::vector<SkippedInput> sk;
    WallLoadOptions o;
    o.route = "moment";
    const FitResult wl = fit_wall_load_moment(r2, o, sk);
    REQUIRE(wl.ok());
    CHECK(sk.empty());
    for (const auto& [k, v] : {std::pair{"c0", 0.8}, {"c1", 0.04}, {"p", 1.5}}) {
      INFO(k << " = " << wl.value(k) << " +- " << wl.stderr_of(k));
      CHECK(std::abs(wl.value(k) - v) < 3.0 * wl.stderr_of(k));
      CHECK(wl.stderr_of(k) < 0.2 * v);
    }
    auto no_z = r2;
    for (auto& s : no_z) s.scalars.erase("z_cm");
    sk.clear();
    CHECK_THROWS_AS(fit_wall_load_moment(no_z, o, sk), chute::InputError);
    CHECK(sk.size() == no_z.size());
  }
  SECTION("wall load by the expansion route: K and a recovered from lambda and z_cm") {
    // Truth lambda = 2 K z_cm / W, z_cm = H/(2 phi) + a V_L^2/(g cos theta), drawn through the
    // generator's power form with c0 = K, c1 = 2 phi K a, p = 2 (the identity (W3)).
    const double k_true = 0.85, a_true = 0.003;
    Truth t2 = t;
    t2.c0 = k_true;
    t2.c1 = 2.0 * t2.phi * k_true * a_true;
    t2.p = 2.0;
    const auto r2 = synthetic_runs(t2, 47);
    std::vector<SkippedInput> sk;
    WallLoadOptions o;
    o.route = "expansion";
    const FitResult wl = fit_wall_load_expansion(r2, o, sk);
    REQUIRE(wl.ok());
    CHECK(sk.empty());
    for (const auto& [k, v] : {std::pair{"K", k_true}, {"a", a_true}}) {
      INFO(k << " = " << wl.value(k) << " +- " << wl.stderr_of(k));
      CHECK(std::abs(wl.value(k) - v) < 3.0 * wl.stderr_of(k));
      CHECK(wl.stderr_of(k) < 0.05 * v);
    }
    CHECK(wl.param("phi").fixed);
    // the closed form the model evaluates: WallLoadExpansion and its power form agree
    const chute::laws::WallLoadExpansion e{wl.value("K"), wl.value("a"), wl.value("phi")};
    const double th = 0.6, v = 30.0;
    CHECK(e.as_power()(6.0, 68.0, chute::laws::froude(v, 6.0, th)) ==
          Approx(e(6.0, 68.0, v, th)).epsilon(1e-13));
    auto no_z = r2;
    for (auto& s : no_z) s.scalars.erase("z_cm");
    sk.clear();
    CHECK_THROWS_AS(fit_wall_load_expansion(no_z, o, sk), chute::InputError);
    CHECK(sk.size() == no_z.size());
  }
  SECTION("hydrostatic wall load: p not identifiable, fixed and reported") {
    Truth t3 = t;
    t3.c1 = 0.0;
    const auto r3 = synthetic_runs(t3, 44);
    std::vector<SkippedInput> sk;
    const FitResult wl = fit_wall_load(r3, WallLoadOptions{}, sk);
    REQUIRE(wl.ok());
    CHECK(wl.param("p").fixed);
    CHECK(std::abs(wl.value("c0") - 1.0) < 2.5 * wl.stderr_of("c0"));
    bool said = false;
    for (const auto& w : wl.warnings) said = said || w.find("p fixed at") != std::string::npos;
    CHECK(said);
  }
  SECTION("periodic runs (no width) cannot give a wall load") {
    auto r4 = runs;
    for (auto& s : r4) s.width = NAN;
    std::vector<SkippedInput> sk;
    CHECK_THROWS_AS(fit_wall_load(r4, WallLoadOptions{}, sk), chute::InputError);
    CHECK(sk.size() == r4.size());
  }
}

TEST_CASE("fit_closures fits everything from synthetic runs", "[calibration][closures]") {
  Truth t;
  const auto runs = synthetic_runs(t, 77);
  InputSet in;
  in.runs = runs;
  ClosureOptions o;
  o.friction.mu_sat = 0.593;
  const Closures c = fit_closures(in, o);
  REQUIRE(c.friction);
  REQUIRE(c.friction->ok());
  REQUIRE(c.friction_basal);
  REQUIRE(c.friction_wall);
  REQUIRE(c.collapse);
  CHECK(c.collapse->p_value > 0.001);
  REQUIRE(c.scaling);
  CHECK(c.scaling->ok());
  CHECK(std::abs(c.alpha_used - 0.2) < 3 * c.scaling->stderr_of("alpha"));
  for (const auto* f : {&c.boundary_basal, &c.boundary_wall, &c.slip, &c.wall_load}) {
    REQUIRE(*f);
    CHECK((*f)->ok());
  }
  CHECK(std::abs(c.friction->value("fr0") - 5.46) < 2.5 * c.friction->stderr_of("fr0"));
  std::cout << "[closures all] mu_min " << c.friction->value("mu_min") << " +- "
            << c.friction->stderr_of("mu_min") << ", fr0 " << c.friction->value("fr0") << " +- "
            << c.friction->stderr_of("fr0") << "; " << c.collapse->summary << "\n";
}

TEST_CASE("scaling: 1-sigma intervals cover the truth ~68 % over 400 noise draws",
          "[calibration][scaling][coverage]") {
  chute::laws::ScalingLaw law;
  auto rng = make_rng(99);
  const int draws = 400;
  int c1[3] = {0, 0, 0}, failed = 0;
  const char* names[3] = {"alpha", "a", "b"};
  const double truth[3] = {law.alpha, law.a, law.b};
  for (int k = 0; k < draws; ++k) {
    const FitResult r = fit_scaling(
        scaling_points(law, {4, 6, 8, 10, 12}, {20, 25, 30, 35, 40, 45, 50}, rng.get()));
    if (!r.ok()) {
      ++failed;
      continue;
    }
    for (int j = 0; j < 3; ++j)
      c1[j] += std::abs(r.value(names[j]) - truth[j]) < r.stderr_of(names[j]);
  }
  CHECK(failed == 0);
  for (int j = 0; j < 3; ++j) {
    const double f = double(c1[j]) / draws;
    std::cout << "[scaling coverage] " << names[j] << ": 1-sigma " << f << "\n";
    CHECK(f > 0.68 - 3.5 * 0.0233);
    CHECK(f < 0.68 + 3.5 * 0.0233);
  }
}

TEST_CASE("fit_closures: runs at one holdup leave the scaling unfitted and say why",
          "[calibration][closures][degenerate]") {
  // Four angles at H = 4 (the first DEM dataset): H^alpha only rescales a and b.
  InputSet in;
  in.runs = synthetic_runs(Truth{}, 78, {4});
  REQUIRE(in.runs.size() > 3);
  ClosureOptions o;
  o.friction.mu_sat = 0.593;
  const Closures one = fit_closures(in, o);
  CHECK_FALSE(one.scaling);
  CHECK(one.alpha_used == paper::alpha);
  bool said = false;
  for (const auto& n : one.notes)
    said = said || (n.find("one holdup (H = 4)") != std::string::npos &&
                    n.find("not identifiable") != std::string::npos);
  CHECK(said);
  REQUIRE(one.friction);
  CHECK(one.friction->ok()); // mu(Fr) does not need a second holdup

  // A second holdup makes it identifiable: the fit runs.
  in.runs = synthetic_runs(Truth{}, 78, {4, 8});
  const Closures two = fit_closures(in, o);
  REQUIRE(two.scaling);
  CHECK(two.scaling->ok());
}
