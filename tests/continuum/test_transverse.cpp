// Transverse model: banded Jacobian, manufactured-solution convergence order, plug limit, hard
// cases (from rest, fine grids, plugs, arrest, runaway).
#include <catch2/catch.hpp>
#include <cmath>
#include <vector>

#include "chute/common/error.hpp"
#include "chute/continuum/lumped.hpp"
#include "chute/continuum/transverse.hpp"

using namespace chute::continuum;
using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;

namespace {
bool all_finite(const std::vector<double>& v) {
  for (double x : v)
    if (!std::isfinite(x)) return false;
  return !v.empty();
}

// The analytic band Jacobian at u against central differences of the right-hand side, and
// nothing outside the tridiagonal.
void check_band_jacobian(const TransverseModel& m, const std::vector<double>& u) {
  const int n = m.nodes();
  std::vector<double> lo(n), di(n), up(n), fp(n), fm(n);
  m.jacobian(u.data(), lo.data(), di.data(), up.data());
  for (int j = 0; j < n; ++j) {
    const double h = 1e-6;
    auto up_ = u, um_ = u;
    up_[j] += h;
    um_[j] -= h;
    m.rhs(0.0, up_.data(), fp.data());
    m.rhs(0.0, um_.data(), fm.data());
    for (int i = std::max(0, j - 1); i <= std::min(n - 1, j + 1); ++i) {
      const double fd = (fp[i] - fm[i]) / (2 * h);
      const double an = i == j ? di[i] : (j < i ? lo[i] : up[i]);
      INFO("i " << i << " j " << j);
      CHECK_THAT(an, WithinAbs(fd, 1e-6 * (1.0 + std::abs(fd))));
    }
    for (int i = 0; i < n; ++i) // banded: nothing outside the tridiagonal
      if (std::abs(i - j) > 1) CHECK(std::abs(fp[i] - fm[i]) == 0.0);
  }
}
} // namespace

TEST_CASE("transverse analytic band Jacobian matches finite differences",
          "[continuum][transverse]") {
  Calibration c = paper_calibration();
  c.rheology.shear_rate_reg = 0.05; // resolve the regularised region with the FD step
  const TransverseModel m(c, {6.0, rad(27.0), 20.0}, 10, 1e-3);
  const int n = m.nodes();
  std::vector<double> u(n);
  for (int i = 0; i < n; ++i) u[i] = 3.0 + std::sin(0.7 * i) + 0.02 * i; // shear of both signs
  check_band_jacobian(m, u);
}

namespace {
// Calibration with the viscous transverse stress (docs/continuum.md, "Transverse model").
Calibration viscous_calibration(double a, double b) {
  Calibration c = paper_calibration();
  c.transverse_stress.form = TransverseStress::Form::viscous;
  c.transverse_stress.a = a;
  c.transverse_stress.b = b;
  return c;
}
} // namespace

TEST_CASE("transverse analytic band Jacobian matches finite differences: viscous stress",
          "[continuum][transverse]") {
  const Calibration c = viscous_calibration(0.4, 0.05);
  const TransverseModel m(c, {6.0, rad(27.0), 20.0}, 10, 1e-3);
  const int n = m.nodes();
  std::vector<double> u(n);
  for (int i = 0; i < n; ++i) u[i] = 0.5 * std::sin(0.9 * i) + 0.03 * i; // u of both signs
  check_band_jacobian(m, u);
}

TEST_CASE("transverse manufactured solution converges at second order", "[continuum][transverse]") {
  // Both stress closures: mu(I) (T depends on s) and viscous (T depends on s and u).
  const bool viscous = GENERATE(false, true);
  const Calibration c = viscous ? viscous_calibration(0.3, 0.05) : paper_calibration();
  const Scene scene{4.0, rad(25.0), 10.0};
  const double w = scene.width, pi = kPi;
  // u_e = c(t) q(y): monotone in y (shear rate >> eps everywhere), both walls moving.
  auto cf = [](double t) { return 1.0 + 0.5 * t; };
  auto q = [&](double y) { return 2.0 + y / w + 0.2 * std::sin(pi * y / w); };
  auto qy = [&](double y) { return 1.0 / w + 0.2 * pi / w * std::cos(pi * y / w); };
  auto qyy = [&](double y) { return -0.2 * (pi / w) * (pi / w) * std::sin(pi * y / w); };
  std::vector<int> grids{10, 20, 40, 80, 160};
  std::vector<double> errors;
  for (int cells : grids) {
    TransverseModel m(c, scene, cells, 1e-6);
    const double lam = m.lambda(0.0); // hydrostatic: independent of the velocity
    TransverseModel::Forcing f;
    // dT(s, u)/dy = T_s s_y + T_u u_y along u_e.
    f.source = [&m, &cf, &q, &qy, &qyy, h = scene.holdup](double t, double y) {
      const double u = cf(t) * q(y), s = cf(t) * qy(y);
      return h * 0.5 * q(y) - m.basal_source(u) - m.shear_stress_ds(s, u) * cf(t) * qyy(y) -
             m.shear_stress_du(s, u) * s;
    };
    f.left = [&m, &cf, &q, &qy, lam](double t) {
      return m.shear_stress(cf(t) * qy(0.0), cf(t) * q(0.0)) - m.wall_stress(cf(t) * q(0.0), lam);
    };
    f.right = [&m, &cf, &q, &qy, lam, w](double t) {
      return m.shear_stress(cf(t) * qy(w), cf(t) * q(w)) + m.wall_stress(cf(t) * q(w), lam);
    };
    m.set_forcing(f);
    std::vector<double> u0(m.nodes());
    for (int i = 0; i < m.nodes(); ++i) u0[i] = cf(0.0) * q(m.y(i));
    TransverseIntegrator integ(m, u0, 1e-11, 1e-13, 100000);
    const double t_end = 2.0;
    REQUIRE_THAT(integ.advance(t_end), WithinRel(t_end, 1e-12));
    const auto u = integ.state();
    double err = 0.0;
    for (int i = 0; i < m.nodes(); ++i) err = std::max(err, std::abs(u[i] - cf(t_end) * q(m.y(i))));
    errors.push_back(err);
  }
  for (size_t k = 1; k < errors.size(); ++k) {
    const double order = std::log(errors[k - 1] / errors[k]) / std::log(2.0);
    INFO((viscous ? "viscous" : "mu(I)") << " cells " << grids[k] << " error " << errors[k]
                                         << " observed order " << order);
    CHECK(order > 1.8);
    CHECK(order < 2.3);
  }
  WARN("manufactured solution max errors (10..160 cells): " << errors[0] << " " << errors[1] << " "
                                                            << errors[2] << " " << errors[3] << " "
                                                            << errors[4]);
}

TEST_CASE("transverse viscous stress: constant viscosity, linear friction, cosh profile",
          "[continuum][transverse]") {
  // eta = a H sqrt(H cos) (b = 0), basal and wall friction linear in u (mu(Fr) with Fr0 -> inf,
  // mu_sat - mu_min = k Fr0), V_b = u, hydrostatic load: eq. (2) steady is
  //   eta u'' = H cos k_b u / sqrt(H cos) - H (sin - cos mu_0)
  // so u = U - A cosh((y - W/2) / l), l^2 = eta sqrt(H cos) / (H cos k_b),
  // U = (tan - mu_0) sqrt(H cos) / k_b,
  // and eta u'(0) = N_w (mu_w0 + k_w u(0) / sqrt(H cos)) fixes A.
  const double a = 0.5, h = 6.0, th = rad(25.0), w = 68.0;
  const double fr0 = 1e9, kb = 0.05, kw = 0.04, mu0 = 0.3, muw0 = 0.2;
  Calibration c = viscous_calibration(a, 0.0);
  c.friction_basal = {mu0, mu0 + kb * fr0, fr0};
  c.friction_wall = {muw0, muw0 + kw * fr0, fr0};
  c.basal_velocity = {1.0, 0.0, 0.0};
  c.wall_load = {}; // hydrostatic
  const Scene s{h, th, w};
  TransverseOptions opt;
  opt.cells = 256;
  opt.rtol = 1e-10;
  opt.atol = 1e-12;
  const Prediction p = predict_transverse(c, s, opt);
  REQUIRE(p.status == Status::steady);
  const double cs = std::cos(th), shc = std::sqrt(h * cs);
  const double eta = a * h * shc;
  const double l = std::sqrt(eta * shc / (h * cs * kb));
  const double big_u = (std::tan(th) - mu0) * shc / kb;
  const double nw = 0.5 * h / (c.wall_load.phi * w) * h * w * cs; // lambda_h H W cos / 2
  const double ch = std::cosh(0.5 * w / l), sh = std::sinh(0.5 * w / l);
  const double big_a = nw * (muw0 + kw * big_u / shc) / (eta * sh / l + nw * kw * ch / shc);
  double err = 0.0, scale = 0.0;
  for (size_t i = 0; i < p.y.size(); ++i) {
    const double exact = big_u - big_a * std::cosh((p.y[i] - 0.5 * w) / l);
    err = std::max(err, std::abs(p.vx_y[i] - exact));
    scale = std::max(scale, std::abs(exact));
  }
  INFO("max error " << err << " of " << scale << "; l = " << l << ", U = " << big_u);
  CHECK(big_u - big_a * ch < 0.5 * big_u); // a real wall layer: u(0) below half the core's
  CHECK(err < 3e-4 * scale); // second order on 256 cells (measured 8e-5)
}

TEST_CASE("transverse reduces to the lumped model in the plug limit", "[continuum][transverse]") {
  // A bulk that never yields (mu_s above any wall stress / Pi) and V_b = V_w = V_L: the profile
  // is a plug and the width-averaged balance is the lumped one.
  Calibration c = paper_calibration();
  c.rheology.mu_s = 2.0;
  c.rheology.mu_2 = 3.0;
  c.rheology.shear_rate_reg = 1e-5;
  c.basal_velocity.alpha = 0.0;
  c.wall_velocity.linear.alpha = 0.0;
  const Scene s{6.0, rad(26.0), 68.0};
  const Prediction l = predict_lumped(c, s);
  const Prediction t = predict_transverse(c, s);
  REQUIRE(l.status == Status::steady);
  REQUIRE(t.status == Status::steady);
  CHECK_THAT(t.V_L, WithinRel(l.V_L, 1e-3));
  CHECK_THAT(t.V_w, WithinRel(l.V_w, 1e-3));
  CHECK(std::abs(t.balance_residual) < 1e-6);
}

TEST_CASE("transverse paper case: plug core, sheared walls, steady",
          "[continuum][transverse][hard]") {
  const Calibration c = paper_calibration();
  const Scene s{6.0, rad(25.0), 68.0};
  const Prediction p = predict_transverse(c, s);
  REQUIRE(p.status == Status::steady);
  REQUIRE(all_finite(p.vx_y));
  CHECK(std::abs(p.balance_residual) < 1e-6); // width-integrated balance
  const int n = static_cast<int>(p.y.size());
  // Zero-shear plug in the core (|du/dy| within a few eps), shear next to the walls.
  const double dy = p.y[1] - p.y[0];
  const double core = std::abs(p.vx_y[n / 2 + 1] - p.vx_y[n / 2]) / dy;
  const double wall = std::abs(p.vx_y[1] - p.vx_y[0]) / dy;
  CHECK(core < 5e-3);
  CHECK(wall > 10.0 * core);
  CHECK(p.vx_y[n / 2] > p.vx_y[0]); // walls slow the flow
  // Symmetric across the channel.
  for (int i = 0; i < n; ++i) CHECK_THAT(p.vx_y[i], WithinRel(p.vx_y[n - 1 - i], 1e-6));
  // From rest reaches the same state.
  TransverseOptions rest;
  rest.start_from_lumped = false;
  const Prediction r = predict_transverse(c, s, rest);
  REQUIRE(r.status == Status::steady);
  CHECK_THAT(r.V_L, WithinRel(p.V_L, 1e-4));
  // Within 10 % of the lumped model (which sees V_w = V_L / H^0.2 instead of u(0)).
  CHECK_THAT(p.V_L, WithinRel(predict_lumped(c, s).V_L, 0.1));
}

TEST_CASE("transverse on fine grids (stiff) converges and stays finite",
          "[continuum][transverse][hard]") {
  const Calibration c = paper_calibration();
  const Scene s{6.0, rad(27.0), 68.0};
  TransverseOptions o;
  std::vector<double> v;
  for (int cells : {64, 256, 1024}) {
    o.cells = cells;
    const Prediction p = predict_transverse(c, s, o);
    REQUIRE(p.status == Status::steady);
    REQUIRE(all_finite(p.vx_y));
    v.push_back(p.V_L);
  }
  CHECK_THAT(v[1], WithinRel(v[2], 1e-3));
  CHECK(std::abs(v[1] - v[2]) <= std::abs(v[0] - v[2]) + 1e-6 * v[2]);
}

TEST_CASE("transverse hard cases: arrest, runaway, 60 deg, small and large H",
          "[continuum][transverse][hard]") {
  const Calibration c = paper_calibration();
  CHECK(predict_transverse(c, {6.0, rad(10.0), 68.0}).status == Status::arrested);
  CHECK(predict_transverse(c, {6.0, rad(-10.0), 68.0}).status == Status::arrested);
  const Prediction back = predict_transverse(c, {6.0, rad(-20.0), 68.0});
  CHECK(back.status == Status::steady);
  CHECK(back.V_L < 0.0);
  const Prediction run = predict_transverse(c, {6.0, rad(40.0), 68.0});
  CHECK(run.status == Status::runaway);
  CHECK(std::isfinite(run.limiting_angle));
  CHECK(predict_transverse(c, {6.0, rad(60.0), 68.0}).status == Status::runaway);
  CHECK(predict_transverse(c, {12.0, rad(60.0), 68.0}).status == Status::runaway);
  // Just below and above the lumped limit for H = 12 (37.5 deg).
  const double lim = limiting_angle(c, {12.0, 0.0, 68.0});
  CHECK(predict_transverse(c, {12.0, lim + rad(0.5), 68.0}).status == Status::runaway);
  const Prediction below = predict_transverse(c, {12.0, lim - rad(2.0), 68.0});
  CHECK(below.status == Status::steady);
  CHECK(all_finite(below.vx_y));
  const Prediction thin = predict_transverse(c, {0.05, rad(25.0), 68.0});
  CHECK(thin.status == Status::steady);
  CHECK(all_finite(thin.vx_y));
  // H = 1e4: walls hold it (lambda ~ 245) except near vertical.
  CHECK(predict_transverse(c, {1e4, rad(40.0), 68.0}).status == Status::arrested);
  const Prediction deep = predict_transverse(c, {1e4, rad(89.0), 68.0});
  CHECK(deep.status == Status::steady);
  CHECK(all_finite(deep.vx_y));
}

TEST_CASE("transverse needs side walls", "[continuum][transverse]") {
  CHECK_THROWS_AS(predict_transverse(paper_calibration(), {6.0, rad(25.0), kNaN}),
                  chute::InputError);
}

TEST_CASE("transverse: CVODE failures carry the flag name", "[continuum][transverse]") {
  TransverseOptions o;
  o.max_steps = 2;
  CHECK_THROWS_WITH(predict_transverse(paper_calibration(), {6.0, rad(25.0), 68.0}, o),
                    Catch::Contains("CV_TOO_MUCH_WORK"));
}
