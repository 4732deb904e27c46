// Transverse viscosity (issue 23): profiles of the transverse model's steady state with known
// a, b (integrated here from the centre line, where the stress vanishes) must give them back.
#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>

#include "chute/calibration/fits.hpp"
#include "chute/common/error.hpp"

using namespace chute;
using namespace chute::calibration;
using Catch::Matchers::WithinRel;

namespace {
struct Truth {
  double a = 0.5, b = 0.035;
  laws::WallFriction mu_b{0.2, 0.593, 6.0};
  laws::BoundaryVelocity v_b{0.85, -1.0, 0.2};
};

// Steady state of docs/continuum.md eq. (2) with T = eta du/dy, eta = H (a sqrt(H cos) + b u):
// dT/dy = -H [sin - cos mu_b(Fr_b(u))], du/dy = T / eta, from the centre (T = 0, u = u_c) to the
// wall by RK4, sampled at the cell centres of a DEM profile (136 cells of 0.5 over W = 68).
runfile::RunSummary model_profile(const Truth& t, double h, double deg, double u_c) {
  const double w = 68.0, th = deg * std::numbers::pi / 180.0, cs = std::cos(th);
  const double sn = std::sin(th), shc = std::sqrt(h * cs);
  auto rhs = [&](double u, double tau, double& du, double& dtau) {
    const double eta = h * (t.a * shc + t.b * std::abs(u));
    du = tau / eta;
    dtau = -h * (sn - cs * t.mu_b(t.v_b(u, h) / shc));
  };
  const int cells = 136, sub = 200;
  const double dy = w / cells, hstep = dy / sub;
  std::vector<double> y(cells), u(cells);
  // Integrate downward in y (step -hstep) from y = W/2; record at y = (i + 1/2) dy.
  double uu = u_c, tau = 0.0, yy = 0.5 * w;
  for (int i = cells / 2 - 1; i >= 0; --i) {
    const double target = (i + 0.5) * dy;
    while (yy - target > 1e-12) {
      const double st = -std::min(hstep, yy - target);
      double k1u, k1t, k2u, k2t, k3u, k3t, k4u, k4t;
      rhs(uu, tau, k1u, k1t);
      rhs(uu + 0.5 * st * k1u, tau + 0.5 * st * k1t, k2u, k2t);
      rhs(uu + 0.5 * st * k2u, tau + 0.5 * st * k2t, k3u, k3t);
      rhs(uu + st * k3u, tau + st * k3t, k4u, k4t);
      uu += st / 6.0 * (k1u + 2 * k2u + 2 * k3u + k4u);
      tau += st / 6.0 * (k1t + 2 * k2t + 2 * k3t + k4t);
      yy += st;
    }
    y[i] = target;
    u[i] = uu;
    y[cells - 1 - i] = w - target;
    u[cells - 1 - i] = uu;
  }
  runfile::RunSummary s;
  s.path = "model_H" + std::to_string(int(h)) + "_" + std::to_string(int(deg));
  s.state = "steady";
  s.steady = true;
  s.holdup = h;
  s.angle_deg = deg;
  s.width = w;
  s.width_recorded = true;
  s.profiles["y"] = y;
  s.profiles["vx_y"] = u;
  return s;
}
} // namespace

TEST_CASE("transverse viscosity: a, b of the model's own profiles recovered",
          "[calibration][transverse]") {
  const Truth t;
  // Centre-line velocities set each run's level: slow dense runs (the a term dominates) and
  // fast ones (the b term), at two holdups.
  std::vector<runfile::RunSummary> runs{model_profile(t, 4.0, 22.0, 14.0),
                                        model_profile(t, 4.0, 32.0, 45.0),
                                        model_profile(t, 6.0, 20.0, 15.0),
                                        model_profile(t, 6.0, 35.0, 65.0)};
  std::vector<SkippedInput> skipped;
  const auto pts = transverse_viscosity_points(runs, t.mu_b, t.v_b, skipped);
  CHECK(skipped.empty());
  REQUIRE(pts.size() == 4 * 67);
  // The stress at the first face is the wall stress: T(0) = int_0^{W/2} src, so it is positive.
  CHECK(pts.front().stress > 0.0);
  const FitResult r = fit_transverse_viscosity(pts);
  INFO(r.reason << " chi2/dof " << r.chi2_dof);
  REQUIRE(r.ok());
  // Second-order discretisation of the integral and the shear rate on the 0.5 grid: within 2 %.
  CHECK_THAT(r.value("a"), WithinRel(t.a, 0.02));
  CHECK_THAT(r.value("b"), WithinRel(t.b, 0.02));
  CHECK(r.stderr_of("a") > 0.0);
  CHECK(r.stderr_of("b") > 0.0);
  CHECK(r.stderr_of("a") < 0.02 * t.a);

  SECTION("a different truth moves the fit with it") {
    Truth u = t;
    u.a = 1.2;
    u.b = 0.01;
    std::vector<runfile::RunSummary> r2{model_profile(u, 4.0, 22.0, 14.0),
                                        model_profile(u, 6.0, 35.0, 65.0),
                                        model_profile(u, 6.0, 27.0, 30.0)};
    std::vector<SkippedInput> sk;
    const FitResult f = fit_transverse_viscosity(transverse_viscosity_points(r2, u.mu_b, u.v_b, sk));
    REQUIRE(f.ok());
    CHECK_THAT(f.value("a"), WithinRel(u.a, 0.02));
    CHECK_THAT(f.value("b"), WithinRel(u.b, 0.05));
  }
}

TEST_CASE("transverse viscosity: runs without walls or profiles are skipped with the reason",
          "[calibration][transverse]") {
  const Truth t;
  runfile::RunSummary periodic = model_profile(t, 4.0, 25.0, 20.0);
  periodic.width = std::nan("");
  runfile::RunSummary bare = model_profile(t, 4.0, 25.0, 20.0);
  bare.profiles.clear();
  runfile::RunSummary ragged = model_profile(t, 4.0, 25.0, 20.0);
  ragged.profiles["y"][3] += 0.1;
  std::vector<SkippedInput> skipped;
  const auto pts =
      transverse_viscosity_points({periodic, bare, ragged}, t.mu_b, t.v_b, skipped);
  CHECK(pts.empty());
  REQUIRE(skipped.size() == 3);
  CHECK_THAT(skipped[0].reason, Catch::Contains("no side walls"));
  CHECK_THAT(skipped[1].reason, Catch::Contains("no profile"));
  CHECK_THAT(skipped[2].reason, Catch::Contains("not uniform"));
  CHECK_THROWS_AS(fit_transverse_viscosity(pts), InputError);
}
