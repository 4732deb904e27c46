// mu(Fr) fits on synthetic data of known truth: recovery, coverage of the 1-sigma intervals,
// robust starts, degenerate data, and the basal/wall collapse test.
#include <catch2/catch.hpp>

#include <cmath>
#include <iostream>

#include "chute/calibration/fits.hpp"
#include "chute/common/error.hpp"
#include "synthetic.hpp"

using namespace chute::calibration;
using namespace chute::calibration::testing;
using Catch::Matchers::WithinRel;

namespace {
bool mentions(const FitResult& r, const std::string& word) {
  for (const auto& p : r.problems)
    if (p.find(word) != std::string::npos) return true;
  return false;
}
} // namespace

TEST_CASE("mu(Fr): synthetic recovery within 2 sigma, mu_sat fixed and free",
          "[calibration][friction]") {
  const auto law = paper_law();
  for (unsigned long seed : {1ul, 2ul, 3ul}) {
    auto rng = make_rng(seed);
    const auto pts = friction_points(law, 40, 0.3, 100.0, 0.01, rng.get());
    for (bool free_sat : {false, true}) {
      FrictionOptions o;
      if (!free_sat) o.mu_sat = 0.593;
      const FitResult r = fit_friction(pts, o);
      INFO("seed " << seed << " free " << free_sat << " " << r.reason);
      REQUIRE(r.ok());
      CHECK(std::abs(r.value("mu_min") - law.mu_min) < 2 * r.stderr_of("mu_min"));
      CHECK(std::abs(r.value("fr0") - law.fr0) < 2 * r.stderr_of("fr0"));
      if (free_sat)
        CHECK(std::abs(r.value("mu_sat") - law.mu_sat) < 2 * r.stderr_of("mu_sat"));
      else
        CHECK(r.param("mu_sat").fixed);
      CHECK(r.covariance.size() == 9);
      CHECK(r.n_points == 40);
      CHECK(r.residuals.size() == 40);
      if (seed == 1)
        std::cout << "[friction recovery] free_sat=" << free_sat << " mu_min " << r.value("mu_min")
                  << " +- " << r.stderr_of("mu_min") << ", fr0 " << r.value("fr0") << " +- "
                  << r.stderr_of("fr0") << ", mu_sat " << r.value("mu_sat") << " +- "
                  << r.stderr_of("mu_sat") << ", chi2/dof " << r.chi2_dof << "\n";
    }
  }
}

TEST_CASE("mu(Fr): 1-sigma intervals cover the truth ~68 % over 400 noise draws",
          "[calibration][friction][coverage]") {
  const auto law = paper_law();
  const int draws = 400;
  for (bool free_sat : {false, true}) {
    auto rng = make_rng(2024 + free_sat);
    int c1[3] = {0, 0, 0}, c2[3] = {0, 0, 0}, failed = 0;
    const double truth[3] = {law.mu_min, law.fr0, law.mu_sat};
    const char* names[3] = {"mu_min", "fr0", "mu_sat"};
    for (int k = 0; k < draws; ++k) {
      const auto pts = friction_points(law, 30, 0.3, 100.0, 0.01, rng.get());
      FrictionOptions o;
      if (!free_sat) o.mu_sat = 0.593;
      const FitResult r = fit_friction(pts, o);
      if (!r.ok()) {
        ++failed;
        continue;
      }
      for (int j = 0; j < (free_sat ? 3 : 2); ++j) {
        const double z = std::abs(r.value(names[j]) - truth[j]) / r.stderr_of(names[j]);
        c1[j] += z < 1.0;
        c2[j] += z < 2.0;
      }
    }
    CHECK(failed == 0);
    // Binomial band: p = 0.68 (t with 27-28 dof gives 0.674), sd = sqrt(p(1-p)/400) = 0.023;
    // accept +- 3.5 sd. The 2-sigma fraction is 0.95 (t: 0.945), sd 0.011, same band.
    for (int j = 0; j < (free_sat ? 3 : 2); ++j) {
      const double f1 = double(c1[j]) / draws, f2 = double(c2[j]) / draws;
      std::cout << "[friction coverage] free_sat=" << free_sat << " " << names[j] << ": 1-sigma "
                << f1 << ", 2-sigma " << f2 << "\n";
      CHECK(f1 > 0.68 - 3.5 * 0.0233);
      CHECK(f1 < 0.68 + 3.5 * 0.0233);
      CHECK(f2 > 0.95 - 3.5 * 0.0109);
      CHECK(f2 < 0.95 + 3.5 * 0.0109);
    }
  }
}

TEST_CASE("mu(Fr): robust starts reach the same optimum or report failure",
          "[calibration][friction][starts]") {
  const auto law = paper_law();
  auto rng = make_rng(7);
  const auto pts = friction_points(law, 30, 0.3, 100.0, 0.01, rng.get());
  for (bool free_sat : {false, true}) {
    FrictionOptions ref_o;
    if (!free_sat) ref_o.mu_sat = 0.593;
    const FitResult ref = fit_friction(pts, ref_o);
    REQUIRE(ref.ok());
    int ok = 0, failed = 0;
    for (double fr0 : {0.01, 0.03, 0.1, 0.3, 1.0, 3.0, 10.0, 30.0, 100.0, 300.0, 1000.0})
      for (double mu_min : {0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.593})
        for (double mu_sat : {0.593, 0.8}) {
          if (!free_sat && mu_sat != 0.593) continue;
          FrictionOptions o = ref_o;
          o.start = free_sat ? std::vector<double>{mu_min, fr0, mu_sat}
                             : std::vector<double>{mu_min, fr0};
          FitResult r;
          REQUIRE_NOTHROW(r = fit_friction(pts, o));
          INFO("start mu_min " << mu_min << " fr0 " << fr0 << " mu_sat " << mu_sat << ": "
                               << r.reason);
          if (r.ok()) {
            ++ok;
            // never a silent wrong answer: a usable result is the optimum
            CHECK_THAT(r.value("mu_min"), WithinRel(ref.value("mu_min"), 1e-6));
            CHECK_THAT(r.value("fr0"), WithinRel(ref.value("fr0"), 1e-6));
            CHECK_THAT(r.value("mu_sat"), WithinRel(ref.value("mu_sat"), 1e-6));
            CHECK_THAT(r.chi2, WithinRel(ref.chi2, 1e-9));
          } else {
            ++failed;
            CHECK_FALSE(r.problems.empty()); // a failure says why
          }
        }
    std::cout << "[friction starts] free_sat=" << free_sat << ": " << ok << " reached the optimum, "
              << failed << " reported failure\n";
    CHECK(ok >= 0.9 * (ok + failed)); // the fitter is not broken
  }
}

TEST_CASE("mu(Fr): degenerate data are reported not identifiable",
          "[calibration][friction][degenerate]") {
  const auto law = paper_law();
  auto rng = make_rng(11);
  SECTION("one Fr value") {
    const auto pts = friction_points(law, 12, 3.0, 3.0, 0.01, rng.get());
    for (bool free_sat : {false, true}) {
      FrictionOptions o;
      if (!free_sat) o.mu_sat = 0.593;
      const FitResult r = fit_friction(pts, o);
      CHECK_FALSE(r.ok());
      CHECK(mentions(r, "not identifiable"));
    }
  }
  SECTION("all Fr << Fr0") {
    const auto pts = friction_points(law, 20, 0.005, 0.05, 0.01, rng.get());
    for (bool free_sat : {false, true}) {
      FrictionOptions o;
      if (!free_sat) o.mu_sat = 0.593;
      const FitResult r = fit_friction(pts, o);
      INFO(r.problems.size());
      CHECK_FALSE(r.ok());
      CHECK((mentions(r, "not identifiable") || !r.converged));
    }
  }
  SECTION("all Fr >> Fr0, mu_sat free") {
    const auto pts = friction_points(law, 20, 500.0, 2000.0, 0.01, rng.get());
    FrictionOptions o;
    const FitResult r = fit_friction(pts, o);
    CHECK_FALSE(r.ok());
  }
  SECTION("too few points is bad input, not a failed fit") {
    const auto pts = friction_points(law, 3, 1.0, 10.0, 0.01, rng.get());
    FrictionOptions o; // 3 free parameters need 4 points
    CHECK_THROWS_AS(fit_friction(pts, o), chute::InputError);
    o.mu_sat = 0.593; // 2 parameters: 3 points are enough
    CHECK_NOTHROW(fit_friction(pts, o));
  }
}

TEST_CASE("mu(Fr): basal and wall points of one law pass the collapse test",
          "[calibration][friction]") {
  auto rng = make_rng(5);
  const auto law = paper_law();
  auto b = friction_points(law, 25, 0.5, 60.0, 0.01, rng.get(), Boundary::basal);
  auto w = friction_points(law, 25, 0.3, 40.0, 0.01, rng.get(), Boundary::wall);
  FrictionOptions o;
  o.mu_sat = 0.593;
  const FitResult fb = fit_friction(b, o), fw = fit_friction(w, o);
  REQUIRE(fb.ok());
  REQUIRE(fw.ok());
  const CollapseTest same = collapse_test(fb, fw);
  CHECK(same.dof == 2);
  CHECK(same.p_value > 0.01);
  // A wall law with a different mu_min is detected.
  auto law2 = law;
  law2.mu_min = 0.32;
  auto w2 = friction_points(law2, 25, 0.3, 40.0, 0.01, rng.get(), Boundary::wall);
  const CollapseTest differ = collapse_test(fb, fit_friction(w2, o));
  CHECK(differ.p_value < 1e-6);
}
