// [diag] boundaries: wall forces, the exact steady balance, touching-grain velocities.
#include <catch2/catch.hpp>

#include <cmath>
#include <random>

#include "chute/dem/diagnostics/boundaries.hpp"
#include "chute/dem/units.hpp"
#include "test_diag_support.hpp"

using namespace chute::dem;
using namespace chute::dem::test;
using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;

TEST_CASE("diag: wall-force sums equal the sum of the wall contact forces", "[diag]") {
  Scene s = diag_scene({"geometry.length=6", "geometry.width=5.9", "geometry.angle_deg=25"});
  std::mt19937_64 rng(3);
  std::normal_distribution<double> g(0, 1);
  Particles p;
  std::int64_t id = 0;
  for (int k = 0; k < 3; ++k)
    for (int j = 0; j < 6; ++j)
      for (int i = 0; i < 6; ++i)
        p.add(id++, {0.5 + i * 0.98, 0.48 + j * 0.99, 0.48 + k * 0.98}, 0.5, 1.0, {3 + g(rng), g(rng), g(rng)});
  for (auto& w : p.w) w = {g(rng), g(rng), g(rng)};
  auto sim = make_sim(s, p);
  StepTally t;
  std::vector<ContactRecord> rec;
  sim->step(&t, &rec);
  const auto f = diag::wall_forces_from_records(rec);
  for (int w = 0; w < 3; ++w) {
    INFO("wall " << w);
    CHECK(norm(t.wall_force[w]) > 1.0);
    CHECK_THAT(f[w].x, WithinAbs(t.wall_force[w].x, 1e-9 * norm(t.wall_force[w])));
    CHECK_THAT(f[w].y, WithinAbs(t.wall_force[w].y, 1e-9 * norm(t.wall_force[w])));
    CHECK_THAT(f[w].z, WithinAbs(t.wall_force[w].z, 1e-9 * norm(t.wall_force[w])));
  }
  CHECK(t.wall_force[kBase].z < 0);    // the base is pushed down
  CHECK(t.wall_force[kWallLow].y < 0); // wall y = 0 pushed to -y
  CHECK(t.wall_force[kWallHigh].y > 0);
}

TEST_CASE("diag: the balance residual and friction ratios of synthetic steady forces", "[diag]") {
  // M g sin th = F_bx + F_wx (x momentum), M g cos th = N_b (no wall weight):
  // tan th - mu_b - mu_w lambda = 0 exactly, sample by sample noise included.
  const double th = deg_to_rad(30), M = 1000;
  diag::Grid g;
  g.width = 20;
  diag::Series s;
  std::mt19937_64 rng(5);
  std::normal_distribution<double> noise(0, 20);
  const int n = 400;
  double sum_fbx = 0, sum_nw = 0;
  for (int k = 0; k < n; ++k) {
    const double fbx = 300 + noise(rng), nw = 500 + noise(rng), nb = M * std::cos(th) + noise(rng);
    // Fluctuations that average to the exact balance: mean force balance with noise.
    s["Fb_x"].push_back(fbx);
    s["Fb_y"].push_back(0.0);
    s["Fb_z"].push_back(-nb);
    s["Flo_x"].push_back(0.5 * (M * std::sin(th) - fbx));
    s["Fhi_x"].push_back(0.5 * (M * std::sin(th) - fbx));
    s["Flo_y"].push_back(-0.5 * nw);
    s["Fhi_y"].push_back(0.5 * nw);
    s["Flo_z"].push_back(0.0);
    s["Fhi_z"].push_back(0.0);
    sum_fbx += fbx;
    sum_nw += nw;
  }
  // Make the mean N_b exactly M g cos th.
  double mnb = 0;
  for (double v : s["Fb_z"]) mnb -= v / n;
  for (double& v : s["Fb_z"]) v -= (M * std::cos(th) - mnb);
  for (const char* k : {"b_n", "b_vx", "b_vy", "b_vz", "b_gx", "b_gy", "b_gz", "b_spin",
                        "w_n", "w_vx", "w_vn", "w_vz", "w_gx", "w_gn", "w_gz", "w_spin"})
    s[k].assign(n, 1.0);
  std::map<std::string, chute::runfile::Scalar> out;
  diag::boundary_scalars({M, 6.0, th, true}, s, {}, n, {}, out);
  const double mfbx = sum_fbx / n, mnw = sum_nw / n;
  CHECK_THAT(out["mu_b"].value, WithinRel(mfbx / (M * std::cos(th)), 1e-9));
  CHECK_THAT(out["mu_w"].value, WithinRel((M * std::sin(th) - mfbx) / mnw, 1e-9));
  CHECK_THAT(out["lambda"].value, WithinRel(mnw / (M * std::cos(th)), 1e-9));
  CHECK_THAT(out["balance_residual"].value, WithinAbs(0.0, 1e-12));
  CHECK_THAT(out["momentum_residual"].value, WithinAbs(0.0, 1e-12));
  CHECK_THAT(out["basal_load"].value, WithinRel(1.0, 1e-12));
  CHECK(out["mu_b"].stderr_ > 0);
  CHECK_THAT(std::tan(th) - out["mu_b"].value - out["mu_w"].value * out["lambda"].value,
             WithinAbs(0.0, 1e-12));
  // Walls carrying 10 % of the weight: the paper's residual is then mu_b (N_b/(M g cos) - 1)...
  for (double& v : s["Fb_z"]) v *= 0.9;
  diag::boundary_scalars({M, 6.0, th, true}, s, {}, n, {}, out);
  CHECK_THAT(out["balance_residual"].value,
             WithinRel(std::tan(th) - mfbx / (0.9 * M * std::cos(th)) - (M * std::sin(th) - mfbx) / (M * std::cos(th)), 1e-9));
  // ... while the x-momentum residual still closes.
  CHECK_THAT(out["momentum_residual"].value, WithinAbs(0.0, 1e-12));
}

TEST_CASE("diag: a packing resting on a horizontal base: F_z,base = M g", "[diag]") {
  Scene s = diag_scene({"geometry.length=6", "geometry.width=\"periodic\"", "geometry.y_period=6",
                        "geometry.angle_deg=0", "contact.stiffness=2e4", "grain.restitution=0.3",
                        "wall.restitution=0.3", "output.diagnostics=[\"boundaries\"]"});
  Particles p;
  std::int64_t id = 0;
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> j(-0.02, 0.02);
  for (int k = 0; k < 3; ++k)
    for (int b = 0; b < 6; ++b)
      for (int i = 0; i < 6; ++i) p.add(id++, {0.5 + i + j(rng), 0.5 + b + j(rng), 0.6 + 1.05 * k}, 0.5, 1.0);
  auto sim = make_sim(s, p);
  sim->run(static_cast<std::uint64_t>(15.0 / sim->dt()));
  Diagnostics d(s);
  for (int k = 0; k < 400; ++k) { // 8000 steps: ~2.4 time units of the residual vibrations
    sim->run(19);
    StepTally t;
    sim->step(&t, nullptr);
    d.sample(*sim, t, nullptr);
  }
  chute::runfile::RunSummary sum;
  d.finalize(*sim, sum);
  INFO("kinetic energy " << sim->kinetic_translational());
  CHECK_THAT(sum.scalars.at("basal_load").value, WithinRel(1.0, 1e-3));
  CHECK_THAT(sum.scalars.at("momentum_residual").value, WithinAbs(0.0, 1e-4));
  CHECK_THAT(sum.scalars.at("balance_residual").value, WithinAbs(0.0, 1e-4));
  CHECK(sum.scalars.count("mu_w") == 0); // no side walls
}

TEST_CASE("diag: touching-grain velocity, spin, slip and temperature", "[diag]") {
  const double U = 4.0, dv = 0.6, r = 0.5;
  Scene s = diag_scene({"geometry.length=8", "geometry.width=8", "output.diagnostics=[\"boundaries\"]"});
  Particles p;
  std::int64_t id = 0;
  // Base row (z = r) rolling without sliding, v_x = U +- dv alternating along x.
  for (int b = 2; b < 6; ++b)
    for (int i = 0; i < 8; ++i) {
      p.add(id++, {0.5 + i, 0.5 + b, r}, r, 1.0, {U + (i % 2 ? dv : -dv), 0, 0});
      p.w.back() = {0, (U + (i % 2 ? dv : -dv)) / r, 0};
    }
  // Side-wall columns rolling on the walls: wall y = 0 needs omega_z = -v_x / r, y = W +v_x / r.
  for (int k = 2; k < 5; ++k)
    for (int i = 0; i < 8; ++i) {
      p.add(id++, {0.5 + i, r, 0.5 + k}, r, 1.0, {U, 0, 0});
      p.w.back() = {0, 0, -U / r};
      p.add(id++, {0.5 + i, 8 - r, 0.5 + k}, r, 1.0, {U, 0, 0});
      p.w.back() = {0, 0, U / r};
    }
  p.add(id++, {4, 4, 4}, r, 1.0, {50, 7, 3}); // not touching anything: ignored
  auto sim = make_sim(s, p);
  Diagnostics d(s);
  sample_n(d, *sim, 3);
  chute::runfile::RunSummary sum;
  d.finalize(*sim, sum);
  const auto& sc = sum.scalars;
  CHECK_THAT(sc.at("V_b").value, WithinRel(U, 1e-12));
  CHECK_THAT(sc.at("omega_b").value, WithinRel(U / r, 1e-12));
  CHECK_THAT(sc.at("g_b").value, WithinAbs(0.0, 1e-9));
  CHECK_THAT(sc.at("T_b").value, WithinRel(dv * dv / 3, 1e-9));
  CHECK_THAT(sc.at("V_w").value, WithinRel(U, 1e-12));
  CHECK_THAT(sc.at("omega_w").value, WithinRel(U / r, 1e-12));
  CHECK_THAT(sc.at("g_w").value, WithinAbs(0.0, 1e-9));
  CHECK_THAT(sc.at("T_w").value, WithinAbs(0.0, 1e-9));
  const double H = static_cast<double>(p.size()) * kPi / 6 / 64.0;
  CHECK_THAT(sc.at("Fr_b").value, WithinRel(U / std::sqrt(H * std::cos(s.angle)), 1e-12));
  // Sliding without spin: the slip is the velocity.
  for (auto& w : sim->particles_mut().w) w = {};
  Diagnostics d2(s);
  sample_n(d2, *sim, 2);
  chute::runfile::RunSummary sum2;
  d2.finalize(*sim, sum2);
  CHECK_THAT(sum2.scalars.at("g_b").value, WithinRel(U, 1e-12));
  CHECK_THAT(sum2.scalars.at("g_w").value, WithinRel(U, 1e-12));
}
