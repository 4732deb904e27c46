// Local rheology (issue 23): invariants against closed forms, the strain rate of a field with
// exact central differences, and the recovery of a known mu(I) and phi(I) from fields written
// as a run file (float32 maps, as an export stores them).
#include <catch2/catch.hpp>

#include <cmath>
#include <numbers>

#include "chute/calibration/rheology.hpp"
#include "chute/common/error.hpp"
#include "rheology_synthetic.hpp"
#include "synthetic.hpp"

using namespace chute::calibration;
using namespace chute::calibration::testing;
using Catch::Matchers::Contains;
using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;

namespace {

/// R sigma R^T for a rotation by `deg` about y (the vorticity axis of a shear in x-z).
Sym3 rotate_about_y(const Sym3& t, double deg) {
  const double a = deg * std::numbers::pi / 180.0, c = std::cos(a), s = std::sin(a);
  const double r[3][3] = {{c, 0, s}, {0, 1, 0}, {-s, 0, c}};
  const double m[3][3] = {{t[0], t[1], t[2]}, {t[1], t[3], t[4]}, {t[2], t[4], t[5]}};
  double o[3][3] = {};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 3; ++k)
        for (int l = 0; l < 3; ++l) o[i][j] += r[i][k] * m[k][l] * r[j][l];
  return {o[0][0], o[0][1], o[0][2], o[1][1], o[1][2], o[2][2]};
}

} // namespace

TEST_CASE("rheology invariants: simple shear against closed forms", "[calibration][rheology]") {
  const double p = 2.0, tau = 0.8, gamma = 0.3;
  // vx = gamma z: D_xz = gamma / 2. Compression positive: the coaxial stress has sigma_xz < 0.
  const Sym3 d = {0, 0, 0.5 * gamma, 0, 0, 0};
  const Sym3 s = {p, 0, -tau, p, 0, p};
  const CellInvariants c = cell_invariants(s, d);
  CHECK_THAT(c.p, WithinRel(p, 1e-14));
  CHECK_THAT(c.tau, WithinRel(tau, 1e-14));
  CHECK_THAT(c.shear_rate, WithinRel(gamma, 1e-14));
  CHECK_THAT(c.mu, WithinRel(tau / p, 1e-14));
  CHECK_THAT(c.inertial, WithinRel(gamma * std::sqrt(6.0 / std::numbers::pi / p), 1e-14));
  CHECK_THAT(c.misalignment_deg, WithinAbs(0.0, 1e-6));

  SECTION("a dilation changes neither the shear rate nor the axes") {
    const Sym3 dd = {0.1, 0, 0.5 * gamma, 0.1, 0, 0.1};
    CHECK_THAT(cell_invariants(s, dd).shear_rate, WithinRel(gamma, 1e-14));
    CHECK_THAT(misalignment_deg(s, dd), WithinAbs(0.0, 1e-6));
  }
  SECTION("the tension-positive sign is 90 degrees off") {
    CHECK_THAT(misalignment_deg({p, 0, tau, p, 0, p}, d), WithinAbs(90.0, 1e-6));
  }
  SECTION("principal stresses along x and z: 45 degrees from the shear's axes") {
    const Sym3 r = {p + tau, 0, 0, p, 0, p - tau};
    CHECK_THAT(cell_invariants(r, d).tau, WithinRel(tau, 1e-14));
    CHECK_THAT(misalignment_deg(r, d), WithinAbs(45.0, 1e-6));
  }
  SECTION("rotating the stress about the vorticity axis rotates the angle") {
    for (double deg : {10.0, 20.0, 30.0}) {
      const Sym3 r = rotate_about_y(s, deg);
      CHECK_THAT(misalignment_deg(r, d), WithinAbs(deg, 1e-6));
      CHECK_THAT(cell_invariants(r, d).tau, WithinRel(tau, 1e-12));
      CHECK_THAT(cell_invariants(r, d).p, WithinRel(p, 1e-12));
    }
  }
  SECTION("rotating both keeps them coaxial and the invariants") {
    const Sym3 rs = rotate_about_y(s, 37.0), rd = rotate_about_y(d, 37.0);
    CHECK_THAT(misalignment_deg(rs, rd), WithinAbs(0.0, 1e-6));
    CHECK_THAT(cell_invariants(rs, rd).shear_rate, WithinRel(gamma, 1e-12));
  }
  SECTION("no shear or an isotropic stress: no axis, NaN") {
    const CellInvariants z = cell_invariants(s, {0, 0, 0, 0, 0, 0});
    CHECK(z.shear_rate == 0.0);
    CHECK(std::isnan(z.misalignment_deg));
    CHECK(std::isnan(misalignment_deg({p, 0, 0, p, 0, p}, d)));
  }
  SECTION("no pressure: mu and I undefined") {
    const CellInvariants z = cell_invariants({0, 0, 0, 0, 0, 0}, d);
    CHECK(std::isnan(z.mu));
    CHECK(std::isnan(z.inertial));
  }
}

TEST_CASE("rheology strain rate: central differences, one-sided at edges, periodic wrap",
          "[calibration][rheology]") {
  chute::runfile::CrossSectionFields f;
  f.n_y = 6, f.n_z = 5, f.dy = 0.5, f.dz = 0.25, f.width = 3.0;
  for (std::size_t j = 0; j < f.n_y; ++j) f.y.push_back((j + 0.5) * f.dy);
  for (std::size_t k = 0; k < f.n_z; ++k) f.z.push_back((k + 0.5) * f.dz);
  auto field = [&](auto fn) {
    std::vector<double> v(f.n_y * f.n_z);
    for (std::size_t k = 0; k < f.n_z; ++k)
      for (std::size_t j = 0; j < f.n_y; ++j) v[k * f.n_y + j] = fn(f.y[j], f.z[k]);
    return v;
  };
  // Quadratics: central differences are exact.
  f.maps["vx"] = field([](double y, double z) { return 0.3 * z * z + 0.2 * y * y + y * z; });
  f.maps["vy"] = field([](double y, double z) { return 0.1 * y * y + 0.4 * z; });
  f.maps["vz"] = field([](double y, double z) { return -0.2 * z * z + 0.5 * y; });
  const std::vector<Sym3> d = strain_rate_field(f);
  const std::size_t k = 2, j = 3;
  const double y = f.y[j], z = f.z[k];
  const Sym3& c = d[k * f.n_y + j];
  CHECK_THAT(c[0], WithinAbs(0.0, 1e-15));
  CHECK_THAT(c[1], WithinRel(0.5 * (0.4 * y + z), 1e-12)); // D_xy = dvx/dy / 2
  CHECK_THAT(c[2], WithinRel(0.5 * (0.6 * z + y), 1e-12)); // D_xz = dvx/dz / 2
  CHECK_THAT(c[3], WithinRel(0.2 * y, 1e-12));             // D_yy
  CHECK_THAT(c[4], WithinRel(0.5 * (0.4 + 0.5), 1e-12));   // D_yz
  CHECK_THAT(c[5], WithinRel(-0.4 * z, 1e-12));            // D_zz
  // The base row: one-sided (vz'' = -0.4: the forward difference is off by dz/2 * 0.4).
  CHECK_THAT(d[j][5], WithinRel(-0.4 * f.z[0] - 0.2 * f.dz, 1e-12));

  SECTION("a neighbour without grains (NaN) gives the one-sided difference; none gives NaN") {
    f.maps["vx"][(k + 1) * f.n_y + j] = std::nan("");
    const Sym3 e = strain_rate_field(f)[k * f.n_y + j];
    const auto& vx = f.maps["vx"];
    CHECK_THAT(e[2], WithinRel(0.5 * (vx[k * f.n_y + j] - vx[(k - 1) * f.n_y + j]) / f.dz, 1e-12));
    f.maps["vx"][(k - 1) * f.n_y + j] = std::nan("");
    CHECK(std::isnan(strain_rate_field(f)[k * f.n_y + j][2]));
  }
  SECTION("periodic y wraps") {
    f.periodic_y = true;
    f.maps["vx"] = field([](double y, double) { return std::sin(2 * std::numbers::pi * y / 3.0); });
    const auto e = strain_rate_field(f);
    const auto& vx = f.maps["vx"];
    CHECK_THAT(e[0][1], WithinRel(0.25 * (vx[1] - vx[f.n_y - 1]) / f.dy, 1e-12));
  }
}

TEST_CASE("rheology: a known mu(I) and phi(I) are recovered from a float32 run file",
          "[calibration][rheology][sanitize]") {
  const auto dir = temp_dir("rheology_truth");
  const RheologyTruth truth;
  const std::string path = (dir / "truth.h5").string();
  write_fields_file(path, sheared_layer(truth));
  const RheologyInputs in = read_rheology_inputs({path}, false);
  REQUIRE(in.fields.size() == 1);
  CHECK(in.fields[0].has("stress_zx")); // the transposes are read when present
  const RheologyOptions o;
  const RheologyResult r = fit_rheology(in.fields, o);
  INFO(r.mu_fit.reason);
  REQUIRE(r.mu_fit.ok());
  CHECK(r.writable());
  CHECK_THAT(r.mu_fit.value("mu_s"), WithinAbs(truth.mu_s, 2e-4));
  CHECK_THAT(r.mu_fit.value("mu_2"), WithinAbs(truth.mu_2, 2e-4));
  CHECK_THAT(r.mu_fit.value("i0"), WithinRel(truth.i0, 2e-3));
  CHECK_THAT(r.phi_fit.value("phi_max"), WithinAbs(truth.phi_max, 1e-5));
  CHECK_THAT(r.phi_fit.value("b"), WithinRel(truth.b, 1e-4));
  CHECK(r.counts.selected > 500);
  CHECK(r.counts.dilute > 0);
  CHECK(r.counts.margin > 0);
  CHECK(r.counts.outside_range > 0); // I > 1 below the free surface
  REQUIRE(r.regions.size() == 4);
  for (const auto& s : r.regions) {
    INFO(to_string(s.region));
    CHECK(s.cells > 0);
    if (s.region == Region::core) {
      CHECK(s.rms_relative < 1e-3);
      CHECK(s.median_misalignment_deg < 0.1); // coaxial by construction
    }
  }
  // The base row's one-sided difference is inexact: the region table shows it.
  CHECK(r.regions[0].rms_relative > r.regions[2].rms_relative);
  for (const auto& w : r.mu_fit.warnings) CHECK_THAT(w, !Contains("grain layers"));

  SECTION("a kernel narrower than D/4 is warned about") {
    FieldsFile f = sheared_layer(truth);
    f.cg_width = 0.1;
    write_fields_file(path, f);
    const RheologyResult n = fit_rheology(read_rheology_inputs({path}, false).fields, o);
    CHECK_THAT(n.mu_fit.warnings.back(), Contains("width 0.1 D resolves the grain layers"));
  }
  std::filesystem::remove_all(dir);
}

TEST_CASE("rheology: mu(I) from noisy points, truth within the standard errors",
          "[calibration][rheology]") {
  const RheologyTruth t;
  auto rng = make_rng(23);
  std::vector<double> in, mu;
  for (int k = 0; k < 400; ++k) {
    const double i = 1e-2 * std::pow(100.0, k / 399.0);
    in.push_back(i);
    mu.push_back(t.mu(i) + gsl_ran_gaussian(rng.get(), 0.01));
  }
  const FitResult r = fit_mu_of_i(in, mu);
  REQUIRE(r.ok());
  CHECK(std::abs(r.value("mu_s") - t.mu_s) < 3 * r.stderr_of("mu_s"));
  CHECK(std::abs(r.value("mu_2") - t.mu_2) < 3 * r.stderr_of("mu_2"));
  CHECK(std::abs(r.value("i0") - t.i0) < 3 * r.stderr_of("i0"));
  CHECK_THAT(std::sqrt(r.chi2_dof), WithinRel(0.01, 0.15)); // the scatter is the noise

  SECTION("one narrow band of I is not identifiable") {
    std::vector<double> i2(50), m2(50);
    for (int k = 0; k < 50; ++k) i2[k] = 1e-3 * (1 + 0.001 * k), m2[k] = t.mu(i2[k]);
    const FitResult n = fit_mu_of_i(i2, m2);
    CHECK_FALSE(n.ok());
  }
  SECTION("too few cells is bad input") {
    CHECK_THROWS_AS(fit_mu_of_i({0.1, 0.2, 0.3}, {0.3, 0.4, 0.5}), chute::InputError);
  }
}

// Hidden: writes the run file of known truth to $CHUTE_RHEOLOGY_SYNTH_DIR/truth.h5, to run
// `chute calibrate rheology` on by hand.
TEST_CASE("make the synthetic rheology run file", "[.make_rheology_synthetic]") {
  const char* env = std::getenv("CHUTE_RHEOLOGY_SYNTH_DIR");
  REQUIRE(env != nullptr);
  std::filesystem::create_directories(env);
  write_fields_file((std::filesystem::path(env) / "truth.h5").string(),
                    sheared_layer(RheologyTruth{}));
}
