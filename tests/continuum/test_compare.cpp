// Fit-and-compare suite on synthetic summaries: a run made from the model passes, a perturbed one
// fails, a non-steady one is skipped.
#include <catch2/catch.hpp>
#include <cmath>

#include "chute/continuum/compare.hpp"
#include "chute/continuum/lumped.hpp"
#include "chute/continuum/transverse.hpp"

using namespace chute::continuum;
using chute::runfile::RunSummary;

namespace {
RunSummary synthetic(const Calibration& c, double h, double a, double w, bool profile) {
  const Prediction p = predict_lumped(c, {h, rad(a), w});
  RunSummary s;
  s.path = "synthetic";
  s.state = "steady";
  s.steady = true;
  s.regime = "SR";
  s.holdup = h;
  s.angle_deg = a;
  s.width = w;
  s.width_recorded = true;
  s.scalars["V_L"] = {p.V_L, 0.01 * p.V_L};
  s.scalars["V_b"] = {p.V_b, 0.01 * p.V_b};
  s.scalars["mu_b"] = {p.mu_b, 0.005};
  s.scalars["V_w"] = {p.V_w, 0.01 * p.V_w};
  s.scalars["mu_w"] = {p.mu_w, 0.005};
  s.scalars["lambda"] = {p.lambda, 0.005};
  if (profile) {
    const Prediction t = predict_transverse(c, {h, rad(a), w});
    // DEM-like bins: cell centres, not the model's nodes.
    for (int i = 0; i < 34; ++i) {
      const double y = (i + 0.5) * w / 34;
      s.profiles["y"].push_back(y);
      std::vector<double> yy{y};
      size_t j = 1;
      while (j + 1 < t.y.size() && t.y[j] < y) ++j;
      const double f = (y - t.y[j - 1]) / (t.y[j] - t.y[j - 1]);
      s.profiles["vx_y"].push_back((1 - f) * t.vx_y[j - 1] + f * t.vx_y[j]);
    }
  }
  return s;
}
const Metric* find(const RunComparison& r, const std::string& key) {
  for (const auto& m : r.metrics)
    if (m.key == key) return &m;
  return nullptr;
}
} // namespace

TEST_CASE("compare: a run made from the model passes, a perturbed one fails",
          "[continuum][compare]") {
  const Calibration c = paper_calibration();
  CompareOptions opt;
  RunSummary s = synthetic(c, 6.0, 25.0, 68.0, true);
  const RunComparison good = compare_run(c, s, opt);
  CHECK(good.outcome == "pass");
  REQUIRE(find(good, "V_L"));
  CHECK(find(good, "V_L")->rel_error < 1e-9);
  CHECK(find(good, "mu_b")->rel_error < 1e-9);
  REQUIRE(find(good, "profile_vx_y"));
  CHECK(find(good, "profile_vx_y")->rel_error < 1e-3); // interpolation only

  s.scalars["V_L"].value *= 1.5;
  const RunComparison bad = compare_run(c, s, opt);
  CHECK(bad.outcome == "fail");
  CHECK_FALSE(find(bad, "V_L")->pass);
  CHECK(find(bad, "V_b")->pass);
  CHECK(bad.reason.find("V_L") != std::string::npos);

  opt.tolerance = 0.6; // a looser tolerance lets it through
  CHECK(compare_run(c, s, opt).outcome == "pass");
}

TEST_CASE("compare: a perturbed profile fails on its RMS difference", "[continuum][compare]") {
  const Calibration c = paper_calibration();
  RunSummary s = synthetic(c, 6.0, 25.0, 68.0, true);
  for (auto& v : s.profiles["vx_y"]) v *= 0.5;
  const RunComparison r = compare_run(c, s, {});
  CHECK(r.outcome == "fail");
  CHECK_THAT(find(r, "profile_vx_y")->rel_error, Catch::Matchers::WithinRel(1.0, 1e-3));
}

TEST_CASE("compare: non-steady skipped, model runaway fails with the limit",
          "[continuum][compare]") {
  const Calibration c = paper_calibration();
  RunSummary s = synthetic(c, 6.0, 25.0, 68.0, false);
  s.steady = false;
  s.state = "finished";
  CHECK(compare_run(c, s, {}).outcome == "skipped");
  CompareOptions loose;
  loose.include_unsteady = true;
  const RunComparison q = compare_run(c, s, loose); // made from the model: passes, marked
  CHECK(q.outcome == "pass");
  CHECK(q.reason.find("not steady") != std::string::npos);
  RunSummary fast = synthetic(c, 6.0, 25.0, 68.0, false);
  fast.angle_deg = 45.0; // the DEM is steady at 45 deg, the hydrostatic model runs away
  const RunComparison r = compare_run(c, fast, {});
  CHECK(r.outcome == "fail");
  CHECK(r.model_status == "runaway");
  CHECK(r.reason.find("limiting angle") != std::string::npos);
}

TEST_CASE("compare: side-wall terms on request, per-metric tolerances", "[continuum][compare]") {
  const Calibration c = paper_calibration();
  RunSummary s = synthetic(c, 6.0, 25.0, 68.0, false);
  CHECK_FALSE(find(compare_run(c, s, {}), "V_w")); // not asked for
  CompareOptions opt;
  opt.wall_metrics = true;
  const RunComparison r = compare_run(c, s, opt);
  for (const char* k : {"V_w", "mu_w", "lambda"}) {
    REQUIRE(find(r, k));
    CHECK(find(r, k)->rel_error < 1e-9);
  }
  s.scalars["V_w"].value *= 1.12; // 12 % off: fails at 10 %, passes at 15 %
  opt.tolerance = 0.10;
  CHECK(compare_run(c, s, opt).outcome == "fail");
  opt.tolerance_for["V_w"] = 0.15;
  const RunComparison ok = compare_run(c, s, opt);
  CHECK(ok.outcome == "pass");
  CHECK_THAT(find(ok, "V_w")->rel_error, Catch::Matchers::WithinRel(0.12 / 1.12, 1e-9));
}

TEST_CASE("compare: a summary without a width is refused, not read as periodic",
          "[continuum][compare]") {
  const Calibration c = paper_calibration();
  RunSummary s = synthetic(c, 6.0, 25.0, 68.0, false);
  s.width = kNaN;
  s.width_recorded = false;
  const RunComparison r = compare_run(c, s, {});
  CHECK(r.outcome == "skipped");
  CHECK(r.reason.find("no width") != std::string::npos);
  s.width_recorded = true; // a recorded NaN is a periodic channel: compared as one
  RunSummary periodic = synthetic(c, 6.0, 25.0, kNaN, false);
  CHECK(compare_run(c, periodic, {}).outcome == "pass");
}

TEST_CASE("profile RMS relative difference", "[continuum][compare]") {
  const std::vector<double> ym{0, 1, 2}, vm{1, 2, 3};
  CHECK(profile_rms_relative(ym, vm, {0.5, 1.5}, {1.5, 2.5}) == 0.0);
  CHECK_THAT(profile_rms_relative(ym, vm, {0.5, 1.5}, {3.0, 5.0}),
             Catch::Matchers::WithinRel(0.5, 1e-12));
}
