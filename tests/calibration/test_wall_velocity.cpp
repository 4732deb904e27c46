// The saturating side-wall velocity (V1): recovery of known r0, F1 from synthetic runs (GSL),
// 1-sigma coverage, bad input, and the calibration file written here and read by the model.
#include <catch2/catch.hpp>

#include <cmath>
#include <iostream>
#include <numbers>

#include "chute/calibration/fits.hpp"
#include "chute/calibration/output.hpp"
#include "chute/common/error.hpp"
#include "chute/continuum/calibration.hpp"
#include "synthetic.hpp"

using namespace chute::calibration;
using namespace chute::calibration::testing;
using Catch::Matchers::Contains;

namespace {
// Runs at H = 4 and 6 over Fr_L = 3-65 (the DEM campaign spans 5-45), V_w drawn from (V1) with
// a relative error of 2 % + 0.05 (the fit's weights), V_L exact (the fit neglects its errors).
std::vector<chute::runfile::RunSummary> wall_runs(const chute::laws::SaturatingWallVelocity& law,
                                                  gsl_rng* rng) {
  std::vector<chute::runfile::RunSummary> runs;
  const double frs[] = {3, 5, 8, 12, 16, 20, 25, 30, 38, 45, 55, 65};
  int k = 0;
  for (double h : {4.0, 6.0})
    for (std::size_t i = 0; i < std::size(frs); ++i) {
      chute::runfile::RunSummary s;
      s.path = "synthetic_wall_" + std::to_string(k++);
      s.state = "steady";
      s.steady = true;
      s.holdup = h;
      s.angle_deg = 18.0 + 2.5 * double(i);
      s.width = 68.0;
      const double sq = std::sqrt(h * std::cos(s.angle_deg * std::numbers::pi / 180.0));
      const double vw = sq * law.froude(frs[i]), e = 0.02 * vw + 0.05;
      s.scalars["V_L"] = {frs[i] * sq, 0.01};
      s.scalars["V_w"] = {vw + gsl_ran_gaussian(rng, e), e};
      runs.push_back(std::move(s));
    }
  return runs;
}
} // namespace

TEST_CASE("closures: wall velocity (V1): r0 and F1 recovered within 3 sigma by GSL",
          "[calibration][closures][wall_velocity]") {
  const chute::laws::SaturatingWallVelocity truth{0.35, 25.0};
  auto rng = make_rng(2027);
  std::vector<SkippedInput> skipped;
  const FitResult r = fit_wall_velocity_saturating(wall_runs(truth, rng.get()), skipped);
  REQUIRE(r.ok());
  CHECK(skipped.empty());
  CHECK(r.n_points == 24);
  for (const auto& [k, v] : {std::pair{"r0", truth.r0}, {"f1", truth.f1}}) {
    INFO(k << " = " << r.value(k) << " +- " << r.stderr_of(k));
    CHECK(std::abs(r.value(k) - v) < 3.0 * r.stderr_of(k));
    CHECK(r.stderr_of(k) < 0.1 * v); // and constrained: not a wide error that covers anything
  }
  CHECK(r.covariance.size() == 4);
  CHECK(r.covariance[1] == r.covariance[2]);
  std::cout << "[wall velocity] r0 " << r.value("r0") << " +- " << r.stderr_of("r0") << ", F1 "
            << r.value("f1") << " +- " << r.stderr_of("f1") << ", chi2/dof " << r.chi2_dof
            << "\n";
}

TEST_CASE("closures: wall velocity (V1): 1-sigma intervals cover the truth ~68 % over 300 draws",
          "[calibration][closures][wall_velocity]") {
  const chute::laws::SaturatingWallVelocity truth{0.4, 20.0};
  auto rng = make_rng(99);
  int in_r0 = 0, in_f1 = 0, n = 0;
  for (int d = 0; d < 300; ++d) {
    std::vector<SkippedInput> skipped;
    const FitResult r = fit_wall_velocity_saturating(wall_runs(truth, rng.get()), skipped);
    if (!r.ok()) continue;
    ++n;
    in_r0 += std::abs(r.value("r0") - truth.r0) < r.stderr_of("r0");
    in_f1 += std::abs(r.value("f1") - truth.f1) < r.stderr_of("f1");
  }
  REQUIRE(n == 300);
  // binomial sd at p = 0.68, n = 300: 2.7 %; the chi2/dof scaling (22 dof) widens it slightly
  CHECK(in_r0 / double(n) > 0.58);
  CHECK(in_r0 / double(n) < 0.78);
  CHECK(in_f1 / double(n) > 0.58);
  CHECK(in_f1 / double(n) < 0.78);
}

TEST_CASE("closures: wall velocity (V1): too few runs, runs without V_w and an unknown form are refused",
          "[calibration][closures][wall_velocity]") {
  auto rng = make_rng(5);
  auto runs = wall_runs({0.35, 25.0}, rng.get());
  runs.resize(4);
  runs[0].scalars.erase("V_w");
  runs[1].scalars["V_w"].stderr_ = 0.0;
  std::vector<SkippedInput> skipped;
  CHECK_THROWS_WITH(fit_wall_velocity_saturating(runs, skipped),
                    Contains("at least 3 runs") && Contains("got 2"));
  REQUIRE(skipped.size() == 2);
  CHECK(skipped[0].source == "synthetic_wall_0");
  CHECK_THAT(skipped[0].reason, Contains("V_w_stderr"));
  InputSet in;
  in.runs = synthetic_runs(Truth{}, 3);
  ClosureOptions o;
  o.friction.mu_sat = 0.593;
  o.wall_velocity = "cubic";
  CHECK_THROWS_WITH(fit_closures(in, o), Contains("'cubic'") && Contains("saturating"));
}

TEST_CASE("closures: wall velocity (V1): calibration file written, read back exactly by the model",
          "[calibration][closures][wall_velocity][toml]") {
  auto rng = make_rng(11);
  std::vector<SkippedInput> skipped;
  Closures c;
  c.wall_velocity = fit_wall_velocity_saturating(wall_runs({0.35, 25.0}, rng.get()), skipped);
  REQUIRE(c.wall_velocity->ok());
  const auto dir = temp_dir("wall_velocity");
  const std::string path = (dir / "c.toml").string();
  write_calibration_file(path, c, {"test", "2026-01-01T00:00:00Z", "test", {"a.h5"}});
  const chute::continuum::Calibration m = chute::continuum::read_calibration(path);
  CHECK(m.wall_velocity.form == chute::laws::WallVelocity::Form::froude_saturating);
  CHECK(m.wall_velocity.saturating.r0 == c.wall_velocity->value("r0")); // 17 digits: exact
  CHECK(m.wall_velocity.saturating.f1 == c.wall_velocity->value("f1"));
  std::filesystem::remove_all(dir);
}
