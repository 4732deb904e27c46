// Whole-engine dynamics against closed forms and invariants.
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <stdexcept>

#include "chute/common/error.hpp"
#include "chute/dem/lammps_data.hpp"
#include "chute/dem/units.hpp"
#include "test_helpers.hpp"

using namespace chute;
using test::operator+;

namespace {
dem::Simulation make(const dem::Scene& s, dem::Particles p) {
  return dem::Simulation(s, dem::derive_contacts(s), std::move(p));
}
bool same_bits(const dem::Vec3& u, const dem::Vec3& v) {
  return u.x == v.x && u.y == v.y && u.z == v.z;
}
/// How many grains differ between two runs in any bit of x, v, w or the periodic image.
std::size_t grains_differing(const dem::Simulation& a, const dem::Simulation& b) {
  const auto &pa = a.particles(), &pb = b.particles();
  std::size_t differ = 0;
  for (std::size_t i = 0; i < pa.size(); ++i)
    differ += !same_bits(pa.x[i], pb.x[i]) || !same_bits(pa.v[i], pb.v[i]) ||
              !same_bits(pa.w[i], pb.w[i]) || pa.img_x[i] != pb.img_x[i];
  return differ;
}
double total_energy(const dem::Simulation& sim, double elastic) {
  return sim.kinetic_translational() + sim.kinetic_rotational() + sim.potential_gravity() + elastic;
}
} // namespace

TEST_CASE("free fall is exact (velocity Verlet with constant force)", "[dem][dynamics]") {
  const auto s = test::scene(test::small_box(6, 0.01, 30));
  dem::Particles p;
  p.add(0, {1, 1, 50}, 0.5, 1.0, {0.3, 0.0, 2.0});
  auto sim = make(s, p);
  const double t = 2000 * sim.dt();
  sim.run(2000);
  const double th = dem::deg_to_rad(30);
  const auto& q = sim.particles();
  const double x = q.x[0].x + q.img_x[0] * s.length;
  CHECK(x == Approx(1 + 0.3 * t + 0.5 * std::sin(th) * t * t).epsilon(1e-12));
  CHECK(q.x[0].z == Approx(50 + 2.0 * t - 0.5 * std::cos(th) * t * t).epsilon(1e-12));
  CHECK(q.v[0].z == Approx(2.0 - std::cos(th) * t).epsilon(1e-12));
}

TEST_CASE("a sphere rolls without slip down a frictional plane: a = (5/7) g sin(theta)",
          "[dem][dynamics]") {
  const double th_deg = 15; // needs mu >= (2/7) tan(theta) = 0.077 for rolling; wall mu = 0.593
  const auto s = test::scene(test::small_box(6, 0.01, th_deg));
  const double th = dem::deg_to_rad(th_deg);
  dem::Particles p;
  const auto d = dem::derive_contacts(s);
  p.add(0, {1, 3, 0.5 - std::cos(th) / d.wall.kn}, 0.5, 1.0); // resting overlap
  dem::Simulation sim(s, d, p);
  sim.run(2000); // let the tangential spring load
  const double v0 = sim.particles().v[0].x, t0 = sim.time();
  sim.run(30000);
  const double a = (sim.particles().v[0].x - v0) / (sim.time() - t0);
  CHECK(a == Approx(5.0 / 7.0 * std::sin(th)).epsilon(0.01));
  // Rolling: the contact point does not slide, v_x = R omega_y.
  CHECK(sim.particles().v[0].x == Approx(0.5 * sim.particles().w[0].y).epsilon(0.01));
}

TEST_CASE("an elastic frictionless gas conserves energy to 1e-4 over 1e5 steps",
          "[dem][dynamics][energy]") {
  const auto s = test::scene(test::small_box(8, 1.0, 0) +
                             std::vector<std::string>{"grain.restitution=1", "wall.restitution=1",
                                                      "grain.friction=0", "wall.friction=0",
                                                      "initial.speed=3"});
  auto sim = make(s, dem::make_initial_packing(s));
  REQUIRE(sim.force_loop_name().find("frictionless") != std::string::npos);
  dem::StepTally t0;
  sim.step(&t0);
  const double e0 = total_energy(sim, t0.elastic_energy);
  double worst = 0;
  std::size_t contacts = 0;
  for (int k = 0; k < 100000; ++k) {
    dem::StepTally t;
    const bool measure = k % 100 == 0;
    sim.step(measure ? &t : nullptr);
    if (measure) {
      worst = std::max(worst, std::fabs(total_energy(sim, t.elastic_energy) - e0) / std::fabs(e0));
      contacts += t.pair_contacts + t.wall_contacts;
    }
  }
  INFO("relative energy drift " << worst << ", contacts seen " << contacts);
  CHECK(contacts > 0);
  CHECK(worst < 1e-4);
}

TEST_CASE("with dissipation, the energy ledger balances and converges with dt",
          "[dem][dynamics][energy]") {
  // kinetic + elastic + dissipated - work of gravity = const. The dissipated power is sampled
  // with the half-step velocities the forces see, so the ledger closes to O(dt/t_c): the residual
  // must be small and fall as the collision is resolved more finely.
  auto residual = [](int steps_per_collision, const std::vector<std::string>& extra) {
    const auto s = test::scene(
        test::small_box(8, 1.5, 20) + extra +
        std::vector<std::string>{"initial.speed=2", "contact.steps_per_collision=" +
                                                        std::to_string(steps_per_collision)});
    auto sim = make(s, dem::make_initial_packing(s));
    dem::StepTally t0;
    sim.step(&t0);
    const double e0 = total_energy(sim, t0.elastic_energy);
    double dissipated = 0, worst = 0;
    const auto steps = static_cast<int>(2.0 / sim.dt());
    for (int k = 0; k < steps; ++k) {
      dem::StepTally t;
      sim.step(&t);
      dissipated += t.dissipated;
      worst = std::max(worst, std::fabs(total_energy(sim, t.elastic_energy) + dissipated - e0));
    }
    return std::make_pair(worst, dissipated);
  };
  for (auto extra : {std::vector<std::string>{"grain.friction=0", "wall.friction=0"},
                     std::vector<std::string>{}}) {
    const auto [r50, d50] = residual(50, extra);
    const auto [r200, d200] = residual(200, extra);
    INFO("friction " << extra.empty() << ": residual/dissipated " << r50 / d50 << " at t_c/50, "
                     << r200 / d200 << " at t_c/200");
    CHECK(d50 > 10.0);
    CHECK(r50 < 0.02 * d50);
    CHECK(r200 < 0.005 * d200);
    CHECK(r200 / d200 < 0.5 * r50 / d50);
  }
}

TEST_CASE("a sliding contact keeps its spring across the periodic seam", "[dem][periodic]") {
  // Two grains touching side by side, sliding past each other along x while crossing x = L.
  // The same motion away from the seam must give the same forces: the seam is invisible.
  auto run = [](double x0) {
    const auto s =
        test::scene(test::small_box(6, 0.01, 0) + std::vector<std::string>{"grain.friction=0.5"});
    dem::Particles p;
    p.add(0, {x0, 2.0, 3.0}, 0.5, 1.0, {1.0, 0.05, 0.0});
    p.add(1, {x0, 2.98, 3.0}, 0.5, 1.0, {0.8, -0.05, 0.0});
    auto sim = make(s, p);
    std::vector<double> fx;
    for (int k = 0; k < 3000; ++k) {
      sim.step();
      fx.push_back(sim.particles().f[0].x);
    }
    return std::make_pair(fx, sim.neighbour_list().rebuild_count);
  };
  const auto [seam, rebuilds] = run(5.9);
  const auto [away, rebuilds_away] = run(2.9);
  REQUIRE(rebuilds > 1);
  double worst = 0, biggest = 0;
  for (std::size_t k = 0; k < seam.size(); ++k) {
    worst = std::max(worst, std::fabs(seam[k] - away[k]));
    biggest = std::max(biggest, std::fabs(away[k]));
  }
  INFO("largest |F_x| " << biggest << ", largest seam difference " << worst);
  CHECK(biggest > 1e-3); // the tangential spring was loaded
  CHECK(worst < 1e-9);
}

TEST_CASE("rebuilding the list every step or every 20 steps gives the same trajectory",
          "[dem][periodic]") {
  const auto s =
      test::scene(test::small_box(6, 2.0, 25) + std::vector<std::string>{"initial.speed=2"});
  auto a = make(s, dem::make_initial_packing(s));
  auto b = make(s, dem::make_initial_packing(s));
  a.set_forced_rebuild_interval(1);
  b.set_forced_rebuild_interval(20);
  a.run(1000);
  b.run(1000);
  double worst = 0;
  const auto &pa = a.particles(), &pb = b.particles();
  for (std::size_t i = 0; i < pa.size(); ++i) {
    const double xa = pa.x[i].x + pa.img_x[i] * s.length, xb = pb.x[i].x + pb.img_x[i] * s.length;
    const double ya = pa.x[i].y + pa.img_y[i] * s.width, yb = pb.x[i].y + pb.img_y[i] * s.width;
    worst =
        std::max({worst, std::fabs(xa - xb), std::fabs(ya - yb), std::fabs(pa.x[i].z - pb.x[i].z),
                  norm(pa.v[i] - pb.v[i]), norm(pa.w[i] - pb.w[i])});
  }
  CHECK(worst < 1e-10);
}

TEST_CASE("the near list scans fewer entries and gives the whole list's bits", "[dem][near]") {
  // An agitated bed: grains collide, part and slide, so the near list (entries within
  // contact.near_skin of touching) is made again and again between Verlet rebuilds. Scanning it
  // instead of the whole list must change no bit; a contact it missed would change many.
  for (const bool walls : {false, true}) {
    auto base = test::small_box(6, 2.0, 25) + std::vector<std::string>{"initial.speed=2"};
    if (walls) base.push_back("geometry.width=6");
    const auto with = test::scene(base);
    const auto without = test::scene(base + std::vector<std::string>{"contact.near_skin=0"});
    auto a = make(with, dem::make_initial_packing(with));
    auto b = make(without, dem::make_initial_packing(without));
    const int steps = 1500;
    a.run(steps);
    b.run(steps);
    INFO((walls ? "side walls" : "periodic in y")
         << ": near list made " << a.near_list_builds() << " times, Verlet list built "
         << a.neighbour_list().rebuild_count << " times in " << steps << " steps");
    CHECK(b.near_list_builds() == 0);
    CHECK(a.near_list_builds() > a.neighbour_list().rebuild_count); // refreshed between rebuilds
    CHECK(a.near_list_builds() < steps / 4);                        // and scanned meanwhile
    CHECK(a.neighbour_list().rebuild_count == b.neighbour_list().rebuild_count);
    CHECK(grains_differing(a, b) == 0);
  }
}

TEST_CASE("a step that opens the next gives whole steps' bits", "[dem][dynamics][open]") {
  // Simulation::run leaves each step but its last open: the second half kick, the next first
  // half kick and the drift in one pass. The same operations on each grain in the same order,
  // so the same bits as step() at a time, for every compiled first half (spins or none, one
  // grain size or sizes read per grain), with threads, through list rebuilds and near-list
  // remakes (their checks read the open drift's bounds). A kick dropped or doubled, or stale
  // bounds, would show.
  const auto chute = std::vector<std::string>{"geometry.length=8", "geometry.width=7",
                                              "geometry.holdup=3", "geometry.angle_deg=30",
                                              "initial.speed=1.5", "contact.stiffness=2e4"};
  const std::vector<std::pair<const char*, std::vector<std::string>>> cases{
      {"spins, one grain size", {"run.threads=1"}},
      {"frictionless: no spins", {"run.threads=1", "grain.friction=0", "wall.friction=0"}},
      {"sizes per grain", {"run.threads=1", "contact.force_loop=\"general\""}},
      {"two threads", {"run.threads=2"}},
  };
  for (const auto& [name, extra] : cases) {
    INFO(name);
    const auto s = test::scene(chute + extra);
    auto whole = make(s, dem::make_initial_packing(s));
    auto open = make(s, dem::make_initial_packing(s));
    const int steps = 2000;
    for (int k = 0; k < steps; ++k) whole.step();
    // Open runs of 3 .. 39 steps, each closed by a measured whole step.
    for (int done = 0, len = 3; done < steps; done += len, len = len % 37 + 3) {
      len = std::min(len, steps - done);
      for (int k = 0; k + 1 < len; ++k) {
        open.step(nullptr, nullptr, true);
        REQUIRE(open.open());
      }
      if (len > 1) CHECK_THROWS_AS(open.save_state(), std::logic_error);
      dem::StepTally t;
      open.step(&t);
      CHECK_FALSE(open.open());
    }
    REQUIRE(open.step_count() == whole.step_count());
    CHECK_FALSE(open.open());
    CHECK(whole.neighbour_list().rebuild_count > 3);
    CHECK(open.neighbour_list().rebuild_count == whole.neighbour_list().rebuild_count);
    CHECK(open.near_list_builds() == whole.near_list_builds());
    CHECK(grains_differing(whole, open) == 0);
    const auto &ha = whole.neighbour_list().history, &hb = open.neighbour_list().history;
    REQUIRE(ha.size() == hb.size());
    std::size_t springs_differing = 0;
    for (std::size_t e = 0; e < ha.size(); ++e) springs_differing += !same_bits(ha[e], hb[e]);
    CHECK(springs_differing == 0);
  }
}

TEST_CASE("a fast plug does not rebuild the list; a sheared one rebuilds at the shear's rate",
          "[dem][periodic]") {
  // A square layer of touching grains on a frictionless flat base, all sliding at U = 20 along
  // x: every pair keeps its distance, so the streamwise-shift criterion never rebuilds, while
  // the grains travel many skins (LAMMPS's absolute criterion would rebuild every ~30 steps).
  // Forcing a rebuild every step must give the same trajectory.
  const auto s = test::scene(test::small_box(6, 0.5, 0) +
                             std::vector<std::string>{"grain.friction=0", "wall.friction=0"});
  auto layer = [](double shear) {
    dem::Particles p;
    std::uint32_t id = 0;
    for (int i = 0; i < 6; ++i)
      for (int j = 0; j < 6; ++j)
        p.add(id++, {0.5 + i, 0.5 + j, 0.5}, 0.5, 1.0, {20.0 + shear * j, 0.0, 0.0});
    return p;
  };
  auto a = make(s, layer(0.0)), b = make(s, layer(0.0));
  b.set_forced_rebuild_interval(1);
  const int steps = 2000;
  a.run(steps);
  b.run(steps);
  const double travelled = 20.0 * steps * a.contacts().dt;
  INFO("plug travelled " << travelled << " D with " << a.neighbour_list().rebuild_count
                         << " list builds");
  CHECK(travelled > 15 * s.skin);
  CHECK(a.neighbour_list().rebuild_count == 1);
  double worst = 0;
  for (std::size_t i = 0; i < a.particles().size(); ++i) {
    const auto &pa = a.particles(), &pb = b.particles();
    const double xa = pa.x[i].x + pa.img_x[i] * s.length, xb = pb.x[i].x + pb.img_x[i] * s.length;
    worst = std::max({worst, std::fabs(xa - xb), norm(pa.v[i] - pb.v[i])});
  }
  CHECK(worst < 1e-10);
  // Rows sliding past each other (1 per row, 5 across the layer) rebuild, since the shear is
  // real, but about (20 + 2.5) / 2.5 times less often than the speed alone would demand.
  auto c = make(s, layer(1.0));
  c.run(steps);
  INFO("sheared layer: " << c.neighbour_list().rebuild_count << " builds");
  CHECK(c.neighbour_list().rebuild_count > 1);
  CHECK(c.neighbour_list().rebuild_count < travelled / (0.5 * s.skin) / 4);
}

TEST_CASE("same seed, same serial result, bit for bit; two scenes in one process agree",
          "[dem][determinism]") {
  const auto s = test::scene(test::small_box(6, 2.0, 25));
  auto a = make(s, dem::make_initial_packing(s));
  a.run(500);
  auto b = make(s, dem::make_initial_packing(s));
  b.run(500);
  for (std::size_t i = 0; i < a.particles().size(); ++i) {
    CHECK(a.particles().x[i].x == b.particles().x[i].x);
    CHECK(a.particles().v[i].z == b.particles().v[i].z);
    CHECK(a.particles().w[i].y == b.particles().w[i].y);
  }
  const auto s2 = test::scene(test::small_box(6, 2.0, 25) + std::vector<std::string>{"run.seed=2"});
  CHECK(dem::make_initial_packing(s2).x[0].x != dem::make_initial_packing(s).x[0].x);
}

TEST_CASE("specialised force loops give the same physics as the general one", "[dem][variants]") {
  // Frictionless: the no-history variant vs the full frictional loop with mu = 0.
  const std::vector<std::string> frictionless{"grain.friction=0", "wall.friction=0",
                                              "initial.speed=2"};
  const auto s1 = test::scene(test::small_box(6, 2.0, 20) + frictionless);
  const auto s2 = test::scene(test::small_box(6, 2.0, 20) + frictionless +
                              std::vector<std::string>{"contact.force_loop=\"general\""});
  auto a = make(s1, dem::make_initial_packing(s1));
  auto b = make(s2, dem::make_initial_packing(s2));
  REQUIRE(a.force_loop_name() != b.force_loop_name());
  a.run(2000);
  b.run(2000);
  for (std::size_t i = 0; i < a.particles().size(); ++i) {
    CHECK(a.particles().x[i].x == b.particles().x[i].x);
    CHECK(a.particles().x[i].z == b.particles().x[i].z);
    CHECK(a.particles().v[i].y == b.particles().v[i].y);
  }
}

TEST_CASE("a scene started from a LAMMPS data file runs exactly as the packing it holds",
          "[dem][lammps]") {
  const auto s = test::scene(test::small_box(6, 2.0, 25));
  auto p = dem::make_initial_packing(s);
  for (std::size_t i = 0; i < p.size(); ++i)
    p.id[i] = static_cast<std::int64_t>(i) + 1; // LAMMPS ids
  const std::string path =
      (std::filesystem::temp_directory_path() / "chute_test_initial_packing.data").string();
  dem::write_lammps_data(path, p, dem::LammpsBox{0, s.length, 0, s.width, 0, 20});
  const auto s2 = test::scene(test::small_box(6, 2.0, 25) +
                              std::vector<std::string>{"initial.lammps_data=\"" + path + "\""});
  auto a = make(s, p);
  auto b = make(s2, dem::initial_particles(s2));
  a.run(300);
  b.run(300);
  // Positions and velocities round-trip exactly (17 digits); the mass comes back as
  // density * pi/6 * d^3, which may differ in the last bit, so trajectories agree to round-off.
  for (std::size_t i = 0; i < p.size(); ++i) {
    CHECK(a.particles().x[i].x == Approx(b.particles().x[i].x).margin(1e-12));
    CHECK(a.particles().v[i].z == Approx(b.particles().v[i].z).margin(1e-12));
  }
  // A packing that does not fit the scene's channel is refused.
  const auto narrow = test::scene({"geometry.length=6", "geometry.width=3", "geometry.holdup=0.1",
                                   "initial.lammps_data=\"" + path + "\""});
  CHECK_THROWS_AS(dem::initial_particles(narrow), chute::InputError);
}
