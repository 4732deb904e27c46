// [diag] coarse-grained cross-section fields: analytic states (lattice, plug, Maxwellian gas,
// solid-body rotation, resting columns).
#include <catch2/catch.hpp>

#include <cmath>
#include <random>

#include "chute/dem/diagnostics/coarse_graining.hpp"
#include "chute/dem/diagnostics/vorticity.hpp"
#include "chute/dem/units.hpp"
#include "test_diag_support.hpp"

using namespace chute::dem;
using namespace chute::dem::test;
using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;

namespace {
constexpr double kV = kPi / 6.0; // grain volume, D = 1
}

TEST_CASE("diag: cell-averaged kernel weights sum to one and mirror at the walls", "[diag]") {
  diag::Axis a{20, 0.5, diag::Edge::Mirror, diag::Edge::Open};
  diag::Kernel1D k(true, 0.4, 3.0);
  for (double p : {0.05, 0.3, 2.0, 5.26, 9.9}) {
    std::vector<diag::Weight> w;
    k.weights(a, p, w);
    double s = 0, m1 = 0;
    for (auto& q : w) s += q.w, m1 += q.w * a.centre(q.index);
    if (p > 1.2 && p < 8.8) CHECK_THAT(s, WithinAbs(1.0, 1e-14)); // nothing lost at the open top
    if (p < 1.2) CHECK_THAT(s, WithinAbs(1.0, 1e-14));           // mirrored, not lost, at the base
    if (p > 1.3 && p < 8.7) CHECK_THAT(m1, WithinAbs(p, 0.02));   // centred
  }
  std::vector<diag::Weight> w;
  diag::Kernel1D bins(false, 0.1, 3.0);
  bins.weights(a, 1.26, w);
  REQUIRE(w.size() == 1);
  CHECK(w[0].index == 2);
  diag::Axis per{10, 1.0, diag::Edge::Periodic, diag::Edge::Periodic};
  CHECK(per.fold(-1) == 9);
  CHECK(per.fold(12) == 2);
  diag::Axis wall{10, 1.0, diag::Edge::Mirror, diag::Edge::Mirror};
  CHECK(wall.fold(-1) == 0);
  CHECK(wall.fold(10) == 9);
  // Exact sphere slabs: a sphere split by a plane through its centre.
  std::vector<diag::Weight> sw;
  diag::sphere_slab_weights(diag::Axis{4, 1.0, diag::Edge::Mirror, diag::Edge::Open}, 2.0, 0.5, sw);
  REQUIRE(sw.size() == 2);
  CHECK_THAT(sw[0].w, WithinAbs(0.5, 1e-15));
  CHECK_THAT(sw[1].w, WithinAbs(0.5, 1e-15));
}

TEST_CASE("diag: a cubic lattice gives its packing fraction, bulk and depth-integrated", "[diag]") {
  const double a = 1.25, L = 10, W = 10;
  const int layers = 8;
  const double phi0 = kV / (a * a * a), H = layers * kV / (a * a);
  SECTION("plain bins aligned with the lattice: exact") {
    Scene s = diag_scene({"geometry.length=10", "geometry.width=10", "geometry.angle_deg=0",
                          "output.field_dy=1.25", "output.field_dz=1.25", "output.field_zmax=15",
                          "output.cg_kernel=\"bins\"", "output.diagnostics=[\"fields\",\"profiles\",\"order\"]"});
    auto sim = make_sim(s, cubic_lattice(L, W, a, layers));
    Diagnostics d(s);
    sample_n(d, *sim, 3);
    DiagResult r = diagnose(d, *sim);
    const auto& phi = r.fields.at("phi");
    const std::size_t ny = 8, nz = 12;
    REQUIRE(phi.size() == ny * nz);
    for (std::size_t k = 0; k < nz; ++k)
      for (std::size_t j = 0; j < ny; ++j)
        CHECK_THAT(phi[k * ny + j], WithinAbs(k < layers ? phi0 : 0.0, 1e-12));
    const auto& pz = r.summary.profiles.at("phi_z");
    const auto& py = r.summary.profiles.at("phi_y");
    for (std::size_t k = 0; k < layers; ++k) CHECK_THAT(pz[k], WithinRel(phi0, 1e-12));
    for (double v : py) CHECK_THAT(v, WithinRel(H, 1e-12));
    CHECK_THAT(r.summary.scalars.at("holdup_check").value, WithinRel(H, 1e-12));
  }
  SECTION("Gaussian kernel wider than the spacing: the bulk value") {
    Scene s = diag_scene({"geometry.length=10", "geometry.width=10", "output.field_dy=0.25",
                          "output.field_dz=0.25", "output.field_zmax=15", "output.cg_width=1.0",
                          "output.diagnostics=[\"fields\",\"profiles\"]"});
    auto sim = make_sim(s, cubic_lattice(L, W, a, layers));
    Diagnostics d(s);
    sample_n(d, *sim, 1);
    DiagResult r = diagnose(d, *sim);
    const auto& phi = r.fields.at("phi");
    const std::size_t ny = 40, nz = 60;
    double worst = 0, col_worst = 0;
    for (std::size_t j = 0; j < ny; ++j) {
      double col = 0;
      for (std::size_t k = 0; k < nz; ++k) {
        col += phi[k * ny + j] * 0.25;
        const double z = (k + 0.5) * 0.25;
        if (z > 3.0 && z < 6.0) worst = std::max(worst, std::abs(phi[k * ny + j] / phi0 - 1));
      }
      col_worst = std::max(col_worst, std::abs(col / H - 1)); // mirrored kernel: no mass lost
    }
    CHECK(worst < 0.01);
    CHECK(col_worst < 0.01);
  }
}

TEST_CASE("diag: a rigid plug moving at U gives v = U and T = 0", "[diag]") {
  const double U = 3.7;
  Scene s = diag_scene({"geometry.length=10", "geometry.width=10", "output.field_zmax=12",
                        "output.diagnostics=[\"fields\",\"profiles\"]"});
  Particles p = cubic_lattice(10, 10, 1.0, 6);
  for (auto& v : p.v) v = {U, 0, 0};
  auto sim = make_sim(s, p);
  Diagnostics d(s);
  sample_n(d, *sim, 4);
  DiagResult r = diagnose(d, *sim);
  int cells = 0;
  for (std::size_t c = 0; c < r.fields.at("rho").size(); ++c) {
    if (!(r.fields.at("rho")[c] > 1e-6)) continue;
    ++cells;
    CHECK_THAT(r.fields.at("vx")[c], WithinRel(U, 1e-12));
    CHECK_THAT(r.fields.at("vy")[c], WithinAbs(0, 1e-12));
    CHECK_THAT(r.fields.at("T")[c], WithinAbs(0, 1e-9));
    CHECK_THAT(r.fields.at("Txz")[c], WithinAbs(0, 1e-9));
  }
  CHECK(cells > 100);
  for (std::size_t k = 0; k < r.summary.profiles.at("vx_z").size(); ++k) {
    const double v = r.summary.profiles.at("vx_z")[k];
    if (std::isfinite(v)) {
      CHECK_THAT(v, WithinRel(U, 1e-12));
      CHECK_THAT(r.summary.profiles.at("T_z")[k], WithinAbs(0, 1e-9));
    }
  }
  CHECK_THAT(r.summary.scalars.at("V_L").value, WithinRel(U, 1e-12));
}

TEST_CASE("diag: a Maxwellian gas of known temperature gives T", "[diag]") {
  const double T0 = 2.0, U = 1.5;
  Scene s = diag_scene({"geometry.length=10", "geometry.width=10", "output.field_dy=2",
                        "output.field_dz=2", "output.field_zmax=12", "output.cg_kernel=\"bins\"",
                        "output.diagnostics=[\"fields\",\"profiles\"]"});
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> ux(0, 10), uz(0.5, 10.5);
  std::normal_distribution<double> g(0, std::sqrt(T0));
  Particles p;
  for (int i = 0; i < 3000; ++i) p.add(i, {ux(rng), ux(rng), uz(rng)}, 0.5, 1.0);
  auto sim = make_sim(s, p);
  Diagnostics d(s);
  StepTally t;
  for (int k = 0; k < 20; ++k) {
    for (auto& v : sim->particles_mut().v) v = {U + g(rng), g(rng), g(rng)};
    d.sample(*sim, t, nullptr);
  }
  DiagResult r = diagnose(d, *sim);
  const auto& rho = r.fields.at("rho");
  double m = 0, tr = 0, txx = 0, tyy = 0, tzz = 0, txy = 0, vx = 0;
  for (std::size_t c = 0; c < rho.size(); ++c) {
    if (!(rho[c] > 0)) continue;
    m += rho[c];
    tr += rho[c] * r.fields.at("T")[c];
    txx += rho[c] * r.fields.at("Txx")[c];
    tyy += rho[c] * r.fields.at("Tyy")[c];
    tzz += rho[c] * r.fields.at("Tzz")[c];
    txy += rho[c] * r.fields.at("Txy")[c];
    vx += rho[c] * r.fields.at("vx")[c];
  }
  CHECK_THAT(tr / m, WithinRel(T0, 0.02));
  CHECK_THAT(txx / m, WithinRel(T0, 0.03));
  CHECK_THAT(tyy / m, WithinRel(T0, 0.03));
  CHECK_THAT(tzz / m, WithinRel(T0, 0.03));
  CHECK_THAT(txy / m, WithinAbs(0, 0.05));
  CHECK_THAT(vx / m, WithinAbs(U, 0.03));
  // The kinetic stress is rho T: stress_xx - stress_contact_xx = rho Txx (no contacts sampled,
  // so only T appears in the rho-weighted profile).
  const auto& Tz = r.summary.profiles.at("T_z");
  for (std::size_t k = 1; k < 5; ++k) CHECK_THAT(Tz[k], WithinRel(T0, 0.05));
}

TEST_CASE("diag: a solid-body rotation in (y, z) gives Omega_x = 2 omega", "[diag]") {
  const double om = 0.3, yc = 5.0, zc = 4.0;
  Scene s = diag_scene({"geometry.length=4", "geometry.width=10", "output.field_dy=0.5",
                        "output.field_dz=0.5", "output.field_zmax=10", "output.cg_kernel=\"bins\"",
                        "output.diagnostics=[\"fields\",\"order\"]"});
  Particles p;
  std::int64_t id = 0;
  for (int k = 0; k < 16; ++k)
    for (int j = 0; j < 20; ++j)
      for (int i = 0; i < 4; ++i) {
        const double y = (j + 0.5) * 0.5, z = (k + 0.5) * 0.5;
        p.add(id++, {i + 0.5, y, z}, 0.5, 1.0, {0.0, -om * (z - zc), om * (y - yc)});
      }
  auto sim = make_sim(s, p);
  Diagnostics d(s);
  sample_n(d, *sim, 2);
  DiagResult r = diagnose(d, *sim);
  const auto& w = r.fields.at("vorticity");
  const std::size_t ny = 20;
  int n = 0;
  for (std::size_t k = 2; k + 3 < 16; ++k)
    for (std::size_t j = 2; j + 2 < ny; ++j) {
      CHECK_THAT(w[k * ny + j], WithinAbs(2 * om, 1e-9));
      ++n;
    }
  CHECK(n > 100);
  CHECK_THAT(r.summary.scalars.at("max_vorticity").value, WithinAbs(2 * om, 1e-9));
}

TEST_CASE("diag: contact stress of resting columns is the weight above", "[diag]") {
  // Columns of 5 touching grains on a 1 D square lattice, theta = 0: the contact between the
  // k-th and (k+1)-th grain carries the weight of the 4 - k grains above it; the base carries 5.
  const int n = 5;
  const double L = 4, W = 4;
  for (const char* kernel : {"\"bins\"", "\"gaussian\""}) {
    Scene s = diag_scene({"geometry.length=4", "geometry.width=4", "geometry.angle_deg=0",
                          "output.field_dy=1", "output.field_dz=0.2", "output.field_zmax=8",
                          std::string("output.cg_kernel=") + kernel, "output.diagnostics=[\"fields\"]"});
    Particles p = cubic_lattice(L, W, 1.0, n);
    std::vector<ContactRecord> rec;
    const std::size_t cols = 16;
    for (std::size_t c = 0; c < cols; ++c) {
      for (int k = 0; k + 1 < n; ++k) {
        const std::uint32_t i = static_cast<std::uint32_t>(k * cols + c), j = i + cols;
        rec.push_back({i, static_cast<std::int32_t>(j), p.x[i], p.x[j], Vec3{0, 0, -double(n - 1 - k)}});
      }
      const Vec3 xb = p.x[c];
      rec.push_back({static_cast<std::uint32_t>(c), -1 - kBase, xb, Vec3{xb.x, xb.y, 0.0}, Vec3{0, 0, double(n)}});
    }
    auto sim = make_sim(s, p);
    Diagnostics d(s);
    REQUIRE(d.needs_records());
    sample_n(d, *sim, 2, &rec);
    DiagResult r = diagnose(d, *sim);
    const auto& szz = r.fields.at("stress_contact_zz");
    const auto& sxz = r.fields.at("stress_contact_xz");
    const std::size_t ny = 4;
    auto row = [&](double z) {
      const std::size_t k = static_cast<std::size_t>(z / 0.2);
      double m = 0;
      for (std::size_t j = 0; j < ny; ++j) m += szz[k * ny + j] / ny;
      return m;
    };
    INFO("kernel " << kernel);
    const bool bins = std::string(kernel) == "\"bins\"";
    const double tol = bins ? 1e-12 : 2e-3; // Gaussian: midpoint quadrature along the branch
    CHECK_THAT(row(0.1), WithinRel(5.0, tol)); // base contact (mirrored kernel at the base)
    if (bins) CHECK_THAT(row(0.5), WithinRel(4.5, 1e-12)); // cell [0.4, 0.6] straddles a centre
    // Cells [k + 0.8, k + 1.0]: at least one cut-off (0.3) from the branch ends for either kernel.
    for (int k = 0; k + 1 < n; ++k) CHECK_THAT(row(k + 0.9), WithinRel(double(n - 1 - k), tol));
    CHECK_THAT(row(6.0), WithinAbs(0.0, 1e-12));
    for (double v : sxz) CHECK_THAT(v, WithinAbs(0.0, 1e-12));
  }
}
