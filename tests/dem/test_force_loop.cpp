// The force loop evaluates contacts in vector lanes, a block of grains at a time (find, load,
// evaluate, add). These tests hold it to the plainest loop there is: every list entry and wall
// in turn, through the same contact law, adding each force as it comes. Same bits required.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cstring>

#include "force_loop_passes.hpp" // dem/src: the engine's private force-loop interface
#include "test_helpers.hpp"

using namespace chute;
using test::operator+;

namespace {

bool same_bits(const dem::Vec3& a, const dem::Vec3& b) {
  return std::memcmp(&a, &b, sizeof a) == 0;
}

/// The contact-by-contact loop, for one variant, in the engine's order of summation: grains
/// from the first up; each gets gravity, its walls, then its own pairs in list order, handing
/// each pair's reaction to the partner at once (a partner is a lower grain, so its reactions
/// arrive after its own terms, in list order).
template <class Tangential, bool SideWalls>
void reference_forces(dem::EngineState& s, const dem::ContactLaw<Tangential>& pair,
                      const dem::ContactLaw<Tangential>& wall, const dem::Periodicity& box,
                      const dem::Vec3& g, double dt, std::size_t& pairs, std::size_t& walls) {
  using dem::Vec3;
  dem::Particles& p = s.particles;
  dem::NeighbourList& nl = s.list;
  const double L = box.length, W = box.width;
  // The walls' lists for the list's rebuild positions, springs carried (the engine makes them
  // once per rebuild; made again for the same positions they are the same).
  s.walls.remake(p, nl.x_at_rebuild, W, SideWalls ? 3 : 1, 0.5 * nl.skin * (1.0 + 1e-9),
                 Tangential::kHasHistory);
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double ri = p.r[i];
    p.f[i] = p.m[i] * g;
    p.t[i] = Vec3{};
    const Vec3 normals[3] = {{0, 0, 1}, {0, 1, 0}, {0, -1, 0}};
    const double overlaps[3] = {ri - p.x[i].z, ri - p.x[i].y, ri - (W - p.x[i].y)};
    for (int w = 0; w < (SideWalls ? 3 : 1); ++w) {
      const auto& listed = s.walls.grain[w];
      Vec3* const hp = s.walls.find(w, std::uint32_t(i));
      Vec3 none{};
      Vec3& h = hp ? *hp : none;
      if (overlaps[w] <= 0.0) {
        if constexpr (Tangential::kHasHistory) h = Vec3{};
        continue;
      }
      // A grain touching a wall must be on its list (else the engine would miss the contact).
      REQUIRE(std::binary_search(listed.begin(), listed.end(), std::uint32_t(i)));
      ++walls;
      Vec3 v_rel = p.v[i];
      if constexpr (Tangential::kHasTorque) v_rel = v_rel - cross(ri * p.w[i], normals[w]);
      Vec3 xi{};
      if constexpr (Tangential::kHasHistory) xi = h;
      const dem::ContactForce cf =
          wall.evaluate(normals[w], overlaps[w], v_rel, p.m[i], dt, &xi, nullptr);
      if constexpr (Tangential::kHasHistory) h = xi;
      p.f[i] += cf.total;
      if constexpr (Tangential::kHasTorque) p.t[i] -= ri * cross(normals[w], cf.tangential);
    }
    for (std::uint32_t e = nl.offsets[i]; e < nl.offsets[i + 1]; ++e) {
      const dem::PairEntry& en = nl.entries[e];
      const std::uint32_t j = en.j;
      const Vec3 d = p.x[i] - Vec3{p.x[j].x + en.sx * L, p.x[j].y + en.sy * W, p.x[j].z};
      const double rsum = ri + p.r[j];
      if (norm2(d) >= rsum * rsum) {
        if constexpr (Tangential::kHasHistory) nl.history[e] = Vec3{};
        continue;
      }
      ++pairs;
      const double dist = std::sqrt(norm2(d));
      const Vec3 n = (1.0 / dist) * d;
      Vec3 v_rel = p.v[i] - p.v[j];
      if constexpr (Tangential::kHasTorque) v_rel = v_rel - cross(ri * p.w[i] + p.r[j] * p.w[j], n);
      Vec3 xi{};
      if constexpr (Tangential::kHasHistory) xi = nl.history[e];
      const dem::ContactForce cf = pair.evaluate(
          n, rsum - dist, v_rel, p.m[i] * p.m[j] / (p.m[i] + p.m[j]), dt, &xi, nullptr);
      if constexpr (Tangential::kHasHistory) nl.history[e] = xi;
      p.f[i] += cf.total;
      p.f[j] -= cf.total;
      if constexpr (Tangential::kHasTorque) {
        const Vec3 tq = cross(n, cf.tangential);
        p.t[i] -= ri * tq;
        p.t[j] -= p.r[j] * tq;
      }
    }
  }
}

struct Outcome {
  std::size_t compared = 0, different = 0, pairs = 0, walls = 0, rebuilds = 0;
  dem::StepTally tally;
};

/// Velocity Verlet as the engine steps (half kick, drift, list check, forces, half kick).
template <bool Rotation, class Forces>
void verlet_step(dem::EngineState& s, const dem::Periodicity& box, double skin, double dt,
                 Forces&& forces, std::size_t& rebuilds) {
  dem::Particles& p = s.particles;
  const double h = 0.5 * dt;
  for (std::size_t i = 0; i < p.size(); ++i) {
    p.v[i] += (h * p.inv_m[i]) * p.f[i];
    p.x[i] += dt * p.v[i];
    if constexpr (Rotation) p.w[i] += (h * p.inv_i[i]) * p.t[i];
  }
  if (s.list.needs_rebuild(p)) {
    s.list.rebuild(p, box, skin, true);
    ++rebuilds;
  }
  forces(s, s.list.rebuild_count);
  for (std::size_t i = 0; i < p.size(); ++i) {
    p.v[i] += (h * p.inv_m[i]) * p.f[i];
    if constexpr (Rotation) p.w[i] += (h * p.inv_i[i]) * p.t[i];
  }
}

/// Runs `sets` for `steps`; from the state reached, evaluates the forces once with the engine's
/// loop (unmeasured and measured) and with the reference, then steps both on for `more` steps
/// (contacts end and begin: the reset of ended springs is exercised); counts the vectors whose
/// bits differ (forces, torques, springs; positions, velocities and spins after stepping).
/// `Uniform`: the loop for one grain size (on a bed of one size); else the loop that reads sizes
/// per grain, on a bed of one size or, with `polydisperse`, of radii 0.4 .. 0.5.
template <class Tangential, bool SideWalls, bool Uniform = true>
Outcome compare(const std::vector<std::string>& sets, std::uint64_t steps, std::uint64_t more,
                int threads = 1, bool polydisperse = false) {
  const dem::Scene scene = test::scene(sets);
  const dem::DerivedContacts c = dem::derive_contacts(scene);
  dem::Particles packing = dem::make_initial_packing(scene);
  if (polydisperse) {
    dem::Particles q;
    for (std::size_t i = 0; i < packing.size(); ++i) {
      const double r = 0.4 + 0.1 * double((i * 37) % 11) / 10.0, m = 8 * r * r * r;
      q.add(packing.id[i], packing.x[i], r, m, packing.v[i]);
    }
    packing = q;
  }
  dem::Simulation sim(scene, c, packing);
  REQUIRE(!(polydisperse && Uniform));
  REQUIRE(sim.force_loop_name().find(polydisperse ? "sized_grains" : "uniform_grains") !=
          std::string::npos);
  sim.run(steps);
  dem::ContactLaw<Tangential> pair{c.grain.normal(), {}}, wall{c.wall.normal(), {}};
  if constexpr (Tangential::kHasHistory) {
    pair.tangential = c.grain.tangential();
    wall.tangential = c.wall.tangential();
  }
  const std::optional<dem::UniformGrain> grain = dem::uniform_grain(sim.particles());
  REQUIRE(grain.has_value() == !polydisperse);
  dem::ForceLoopImpl<Tangential, SideWalls, Uniform> loop(
      pair, wall, grain.value_or(dem::UniformGrain{}), "under test");
  const dem::Periodicity box = sim.box();
  const dem::Vec3 g = sim.gravity();

  dem::EngineState engine = sim.save_state(), measured = engine, reference = engine;
  dem::ThreadWork work;
  std::uint64_t prepared_for = ~0ull;
  const auto engine_forces = [&](dem::EngineState& s, std::uint64_t list) {
    if (list != prepared_for)
      work.prepare(s.list, s.particles.size(), threads, scene.near_skin), prepared_for = list;
    dem::ForceLoopContext ctx{s, box, g, c.dt, work};
    loop.compute(ctx, nullptr, nullptr);
  };
  Outcome out;
  const auto reference_step = [&](dem::EngineState& s, std::uint64_t) {
    std::size_t pairs = 0, walls = 0;
    reference_forces<Tangential, SideWalls>(s, pair, wall, box, g, c.dt, pairs, walls);
  };
  engine_forces(engine, engine.list.rebuild_count);
  // The engine's own stepping (Simulation::step: its drift bounds and rebuild checks, its
  // integration loops over the threads' ranges) from this state must follow the plain
  // integrator too.
  dem::Simulation stepped(scene, c, dem::make_initial_packing(scene));
  stepped.load_state(engine);
  dem::ThreadWork work_m; // it remembers which contacts were touching: one per state
  work_m.prepare(measured.list, measured.particles.size(), threads, scene.near_skin);
  dem::ForceLoopContext ctx_m{measured, box, g, c.dt, work_m};
  loop.compute(ctx_m, &out.tally, nullptr);
  reference_forces<Tangential, SideWalls>(reference, pair, wall, box, g, c.dt, out.pairs,
                                          out.walls);

  const auto count = [&](const std::vector<dem::Vec3>& a, const std::vector<dem::Vec3>& b) {
    REQUIRE(a.size() == b.size());
    for (std::size_t k = 0; k < a.size(); ++k) {
      ++out.compared;
      out.different += !same_bits(a[k], b[k]);
    }
  };
  const auto count_state = [&](const dem::EngineState& a, const dem::EngineState& b) {
    count(a.particles.f, b.particles.f);
    count(a.particles.t, b.particles.t);
    count(a.list.history, b.list.history);
    // The walls' springs grain by grain (a grain not listed has none: zero). The lists
    // themselves may differ: a loop told no drift (infinite) lists for the present positions.
    for (int w = 0; w < 3; ++w)
      for (const auto* s : {&a.walls.grain[w], &b.walls.grain[w]})
        for (const std::uint32_t i : *s) {
          const dem::Vec3 *ha = a.walls.find(w, i), *hb = b.walls.find(w, i);
          ++out.compared;
          out.different += !same_bits(ha ? *ha : dem::Vec3{}, hb ? *hb : dem::Vec3{});
        }
  };
  count_state(engine, reference);
  count_state(measured, reference);

  std::size_t rebuilds_ref = 0;
  for (std::uint64_t k = 0; k < more; ++k) {
    verlet_step<Tangential::kHasTorque>(engine, box, scene.skin, c.dt, engine_forces, out.rebuilds);
    verlet_step<Tangential::kHasTorque>(reference, box, scene.skin, c.dt, reference_step,
                                        rebuilds_ref);
  }
  CHECK(out.rebuilds == rebuilds_ref);
  stepped.run(more);
  count(stepped.particles().x, reference.particles.x);
  count(stepped.particles().v, reference.particles.v);
  count(stepped.particles().w, reference.particles.w);
  count(stepped.particles().f, reference.particles.f);
  count_state(engine, reference);
  count(engine.particles.x, reference.particles.x);
  count(engine.particles.v, reference.particles.v);
  count(engine.particles.w, reference.particles.w);
  return out;
}

// A walled chute flowing slowly after the lattice has fallen: a bed of sticking and sliding
// contacts, springs carried across rebuilds and the seam, grains on the base and both walls.
const std::vector<std::string> kChute = {
    "geometry.length=8", "geometry.width=7",      "geometry.holdup=3", "geometry.angle_deg=22",
    "initial.speed=0.3", "contact.stiffness=2e4", "run.threads=1"};

} // namespace

TEST_CASE("the lane-batched force loop gives the contact-by-contact loop's bits",
          "[dem][variants]") {
  SECTION("friction, side walls") {
    const Outcome o = compare<dem::TangentialSpringCoulomb, true>(kChute, 12000, 1500);
    INFO("pairs " << o.pairs << ", walls " << o.walls); // 139 and 38 when written
    CHECK(o.pairs > 70); // the state is a real bed of 320 grains: many contacts ...
    CHECK(o.walls > 20); // ... on the base and the walls
    CHECK(o.compared > 1000);
    CHECK(o.rebuilds > 0); // the stepping crossed list rebuilds
    CHECK(o.different == 0);
    CHECK(o.tally.pair_contacts == o.pairs); // the measured pass counts what it evaluates
    CHECK(o.tally.wall_contacts == o.walls);
  }
  SECTION("friction, periodic in y") {
    const Outcome o = compare<dem::TangentialSpringCoulomb, false>(
        test::small_box(7, 3, 30) +
            std::vector<std::string>{"initial.speed=1.5", "contact.stiffness=2e4"},
        12000, 1500);
    CHECK(o.pairs > 40); // 80 when written
    CHECK(o.different == 0);
    CHECK(o.tally.pair_contacts == o.pairs);
    CHECK(o.tally.wall_contacts == o.walls);
  }
  SECTION("frictionless, side walls") {
    const Outcome o = compare<dem::NoTangential, true>(
        kChute + std::vector<std::string>{"grain.friction=0", "wall.friction=0"}, 12000, 1500);
    CHECK(o.pairs > 20); // 47 when written
    CHECK(o.different == 0);
  }
  SECTION("sizes read per grain, on a bed of one size") {
    const Outcome o = compare<dem::TangentialSpringCoulomb, true, false>(kChute, 12000, 1500);
    CHECK(o.pairs > 70);
    CHECK(o.walls > 20);
    CHECK(o.different == 0);
  }
  SECTION("sizes read per grain, polydisperse bed (radii 0.4 .. 0.5)") {
    const Outcome o =
        compare<dem::TangentialSpringCoulomb, true, false>(kChute, 12000, 1500, 1, true);
    INFO("pairs " << o.pairs << ", walls " << o.walls); // 81 and 15 when written
    CHECK(o.pairs > 40);
    CHECK(o.walls > 8);
    CHECK(o.rebuilds > 0);
    CHECK(o.different == 0);
  }
}

// Threads take blocks as they come free and gather the reactions after a barrier; the order of
// every sum is fixed, so any thread count must give the one-thread bits (the reference's).
TEST_CASE("any number of threads gives the contact-by-contact loop's bits", "[dem][threads]") {
  for (int threads : {2, 3, 7}) {
    INFO(threads << " threads");
    const Outcome o = compare<dem::TangentialSpringCoulomb, true>(kChute, 12000, 1500, threads);
    CHECK(o.pairs > 70);
    CHECK(o.rebuilds > 0);
    CHECK(o.different == 0);
    CHECK(o.tally.pair_contacts == o.pairs);
    CHECK(o.tally.wall_contacts == o.walls);
  }
  const Outcome o = compare<dem::NoTangential, true>(
      kChute + std::vector<std::string>{"grain.friction=0", "wall.friction=0"}, 12000, 1500, 2);
  CHECK(o.pairs > 20);
  CHECK(o.different == 0);
  // Pairs of two sizes give j its own torque: the kept reactions carry it.
  const Outcome q =
      compare<dem::TangentialSpringCoulomb, true, false>(kChute, 12000, 1500, 3, true);
  CHECK(q.pairs > 40); // the polydisperse bed's bound above
  CHECK(q.different == 0);
}

// The wall screen: a block meets a wall only if one of its grains was within skin/2 of it at the
// list's rebuild, which holds while no grain has moved more than skin/2 across the channel.
// A grain carried from the top of the bed onto the base (farther than that) must still meet
// the base once the loop is told how far it went; told it went nowhere, the screen skips it,
// which shows the screen is what decides.
TEST_CASE("the wall screen skips far blocks and gives way when grains cross the channel",
          "[dem][variants]") {
  const dem::Scene scene = test::scene(kChute);
  const dem::DerivedContacts c = dem::derive_contacts(scene);
  dem::Simulation sim(scene, c, dem::make_initial_packing(scene));
  sim.run(12000);
  dem::EngineState s = sim.save_state();
  const dem::ContactLaw<dem::TangentialSpringCoulomb> pair{c.grain.normal(), c.grain.tangential()},
      wall{c.wall.normal(), c.wall.tangential()};
  dem::ForceLoopImpl<dem::TangentialSpringCoulomb, true, true> loop(
      pair, wall, *dem::uniform_grain(s.particles), "under test");
  const dem::Periodicity box = sim.box();
  const dem::Vec3 g = sim.gravity();
  dem::ThreadWork work;
  work.prepare(s.list, s.particles.size(), 1, scene.near_skin);
  const auto walls_met = [&](double drift) {
    dem::ForceLoopContext ctx{s, box, g, c.dt, work, drift};
    dem::StepTally t;
    loop.compute(ctx, &t, nullptr);
    return t.wall_contacts;
  };
  const std::size_t before = walls_met(0.0); // makes the walls' lists for the rebuild positions
  REQUIRE(work.walls_screened);
  // The highest grain of a block the screen keeps off the base.
  std::size_t top = s.particles.size();
  for (std::size_t b = 0; b < work.block_count(); ++b)
    if (work.wall_grain_count(b, 0) == 0)
      for (std::size_t i = work.blocks[b]; i < work.blocks[b + 1]; ++i)
        if (top == s.particles.size() || s.particles.x[i].z > s.particles.x[top].z) top = i;
  REQUIRE(top < s.particles.size()); // a 3-D-deep bed has blocks far from the base
  CHECK(walls_met(0.0) == before);   // nothing moved: the same contacts through the screen
  const double dz = s.particles.x[top].z - 0.45; // onto the base, overlapping it by 0.05
  REQUIRE(dz > 0.5 * s.list.skin);
  s.particles.x[top].z = 0.45;
  CHECK(walls_met(dz) == before + 1); // told the truth: lists for the present positions
  CHECK(walls_met(0.0) == before);    // told nothing moved: the screen keeps the block away
}

// The screen's fallback in a whole run: with a forced rebuild interval the list is never rebuilt
// while a lone grain falls 2.5 D onto the base and drifts 3 D into a side wall, far beyond the
// skin/2 the screen assumes. The step reports that drift, so the walls' lists are made for the
// present positions and the run is the skin rule's (which rebuilds as the grain moves) bit for
// bit, bounces included (but for x, wrapped at rebuilds); with the lists of the rebuild
// positions alone the grain would fall through the base.
TEST_CASE("a forced rebuild interval turns the wall screen off when grains cross the channel",
          "[dem][variants]") {
  const dem::Scene scene = test::scene(kChute);
  const dem::DerivedContacts c = dem::derive_contacts(scene);
  dem::Particles one;
  one.add(0, {4.0, 3.5, 3.0}, 0.5, 1.0, {0.0, 1.5, 0.0});
  dem::Simulation skin_rule(scene, c, one), forced(scene, c, one);
  forced.set_forced_rebuild_interval(1000000000); // never within the run
  double z_min = 1e9, y_max = -1e9;
  for (int k = 0; k < 40000; ++k) {
    skin_rule.step();
    forced.step();
    z_min = std::min(z_min, forced.particles().x[0].z);
    y_max = std::max(y_max, forced.particles().x[0].y);
  }
  CHECK(skin_rule.neighbour_list().rebuild_count > forced.neighbour_list().rebuild_count);
  CHECK(z_min < 0.5);        // it reached the base ...
  CHECK(z_min > 0.45);       // ... and bounced on it
  CHECK(y_max > 6.5);        // it reached the wall at y = 7 ...
  CHECK(y_max < 7.0 - 0.45); // ... and bounced on it
  // x is wrapped into the box at rebuilds, which rounds differently; nothing depends on x here.
  const dem::Particles &a = skin_rule.particles(), &b = forced.particles();
  CHECK(a.x[0].y == b.x[0].y);
  CHECK(a.x[0].z == b.x[0].z);
  CHECK(std::fabs((a.x[0].x + a.img_x[0] * scene.length) - (b.x[0].x + b.img_x[0] * scene.length)) <
        1e-9);
  CHECK(same_bits(skin_rule.particles().v[0], forced.particles().v[0]));
  CHECK(same_bits(skin_rule.particles().w[0], forced.particles().w[0]));
}
