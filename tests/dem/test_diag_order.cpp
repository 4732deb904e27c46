// [diag] order parameters: layering index, skewness, regime rules.
#include <catch2/catch.hpp>

#include <cmath>
#include <random>

#include "chute/dem/diagnostics/coarse_graining.hpp"
#include "chute/dem/diagnostics/layering.hpp"
#include "chute/dem/diagnostics/profiles.hpp"
#include "chute/dem/diagnostics/regime.hpp"
#include "chute/dem/diagnostics/skewness.hpp"
#include "test_diag_support.hpp"

using namespace chute::dem;
using namespace chute::dem::test;
using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;

TEST_CASE("diag: the layering index of a perfect layered lattice is 1", "[diag]") {
  Scene s = diag_scene({"geometry.length=10", "geometry.width=10", "geometry.angle_deg=0",
                        "output.field_zmax=20",
                        "output.diagnostics=[\"fields\",\"profiles\",\"order\"]"});
  auto sim = make_sim(s, cubic_lattice(10, 10, 1.0, 10));
  Diagnostics d(s);
  sample_n(d, *sim, 2);
  DiagResult r = diagnose(d, *sim);
  CHECK(r.summary.scalars.at("layering_index").value == 1.0);
  // The profile itself: phi_z integrates to H = 10 pi/6 and the layer mean is pi/6.
  const auto& pz = r.summary.profiles.at("phi_z");
  double h = 0;
  for (double v : pz) h += v * 0.1;
  CHECK_THAT(h, WithinRel(10 * M_PI / 6, 1e-12));
  double layer = 0;
  for (int k = 30; k < 40; ++k) layer += pz[k] / 10;
  CHECK_THAT(layer, WithinRel(M_PI / 6, 1e-12));
  const diag::Layering L = diag::layering_index(r.summary.profiles.at("z"), pz, 0.1);
  CHECK(L.layers == 8); // layers [1,2) .. [8,9): top below z_95 = 9.5
}

TEST_CASE("diag: the layering index of a uniform random gas is 0", "[diag]") {
  Scene s = diag_scene({"geometry.length=20", "geometry.width=20", "output.field_zmax=25"});
  const diag::Grid g = diag::make_grid(s);
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> ux(0, 20), uz(0.5, 20.5);
  std::vector<double> vol_z(g.z.n, 0.0);
  const int samples = 20;
  for (int k = 0; k < samples; ++k) {
    Particles p;
    for (int i = 0; i < 4600; ++i) p.add(i, {ux(rng), ux(rng), uz(rng)}, 0.5, 1.0);
    diag::add_slab_volumes(g, p, vol_z.data(), nullptr);
  }
  const auto phi = diag::phi_z_from_volumes(g, vol_z, samples);
  std::vector<double> z(g.z.n);
  for (std::size_t k = 0; k < z.size(); ++k) z[k] = g.z.centre(k);
  const diag::Layering L = diag::layering_index(z, phi, g.z.h);
  CHECK(L.layers >= 15);
  CHECK(L.index == 0.0);
  // The same gas with every other layer emptied (a layered gas) is fully layered.
  std::vector<double> phil = phi;
  for (std::size_t k = 0; k < z.size(); ++k)
    if (std::fmod(z[k], 1.0) < 0.3) phil[k] *= 0.2;
  CHECK(diag::layering_index(z, phil, g.z.h).index == 1.0);
}

TEST_CASE("diag: skewness of symmetric and asymmetric profiles", "[diag]") {
  const int n = 2000;
  const double W = 68;
  std::vector<double> y(n), sym(n), ramp(n);
  for (int j = 0; j < n; ++j) {
    y[j] = (j + 0.5) * W / n;
    sym[j] = std::exp(-std::pow((y[j] - W / 2) / 7, 2)) + 0.3;
    ramp[j] = y[j]; // triangular density on [0, W] with its mode at W
  }
  CHECK_THAT(diag::skewness(y, sym), WithinAbs(0.0, 1e-12));
  CHECK_THAT(diag::skewness(y, ramp), WithinAbs(-2 * std::sqrt(2.0) / 5, 1e-5));
  // Two points: weights 1 at y = 10 and 3 at y = 50, a Bernoulli of p = 3/4: (1 - 2p)/sqrt(p q).
  std::vector<double> y2 = {10, 30, 50}, p2 = {1, 0, 3};
  const double p = 0.75;
  CHECK_THAT(diag::skewness(y2, p2), WithinRel((1 - 2 * p) / std::sqrt(p * (1 - p)), 1e-12));
}

TEST_CASE("diag: S(t) of grains: symmetric lattice 0, a lopsided one per the formula", "[diag]") {
  Scene s = diag_scene({"geometry.length=10", "geometry.width=10", "output.field_dy=1",
                        "output.diagnostics=[\"profiles\",\"order\"]"});
  Particles p = cubic_lattice(10, 10, 1.0, 3);
  auto sim = make_sim(s, p);
  Diagnostics d(s);
  sample_n(d, *sim, 1);
  // Move every grain of the last 3 rows (y > 7) up to a second copy: more weight at large y.
  Particles q = p;
  std::int64_t id = static_cast<std::int64_t>(q.size());
  for (std::size_t i = 0; i < p.size(); ++i)
    if (p.x[i].y > 7) q.add(id++, {p.x[i].x, p.x[i].y, p.x[i].z + 3.0}, 0.5, 1.0);
  auto sim2 = make_sim(s, q);
  Diagnostics d2(s);
  sample_n(d2, *sim2, 1);
  DiagResult a = diagnose(d, *sim), b = diagnose(d2, *sim2);
  REQUIRE(a.skewness.size() == 1);
  CHECK_THAT(a.skewness[0], WithinAbs(0.0, 1e-12));
  // Rows at y = 0.5 .. 9.5 with weights 1 (7 rows) and 2 (3 rows), each inside its 1 D slab.
  std::vector<double> y, w;
  for (int j = 0; j < 10; ++j) {
    y.push_back(j + 0.5);
    w.push_back(j >= 7 ? 2.0 : 1.0);
  }
  CHECK_THAT(b.skewness[0], WithinRel(diag::skewness(y, w), 1e-12));
  CHECK(b.skewness[0] < -0.1);
}

TEST_CASE("diag: regime rules", "[diag]") {
  diag::RegimeInputs in;
  in.steady = true;
  in.width = 68;
  in.core = {0.6, 34, 3, 0.58}; // dense down to the base
  in.max_vorticity = 0.05;
  in.roll_centre_distance = 17;
  in.skewness_std = in.skewness_mean = 0.01;
  CHECK(diag::classify_regime(in) == "U");
  in.max_vorticity = 0.15;
  in.roll_sense = -1;
  CHECK(diag::classify_regime(in) == "R-");
  in.roll_centre_distance = 4;
  in.layering_index = 0.08; // rolls near the walls in an unlayered bed: still the full-width pair
  CHECK(diag::classify_regime(in) == "R-");
  in.layering_index = 0.6; // dense and layered with side rolls: the paper's SR
  CHECK(diag::classify_regime(in) == "SR");
  in.core = {0.55, 34, 8, 0.1}; // a dense core over a dilute base
  CHECK(diag::classify_regime(in) == "C");
  in.skewness_std = 0.2;
  CHECK(diag::classify_regime(in) == "AC");
  // A bed at rest is arrested whatever its maps show; a slow flow is not.
  in.v_l = 9.9e-4;
  CHECK(diag::classify_regime(in) == "arrested");
  in.v_l = -9.9e-4;
  CHECK(diag::classify_regime(in) == "arrested");
  in.v_l = 1.0e-3;
  CHECK(diag::classify_regime(in) == "AC");
  in.v_l = 0.0;
  in.steady = false;
  CHECK(diag::classify_regime(in) == "not steady");
}
