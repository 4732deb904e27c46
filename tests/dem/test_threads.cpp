// Threads share the work, not the physics: the list is the serial one entry for entry, a thread
// count repeats itself bit for bit, and different counts differ only by summation order.
#include <catch2/catch.hpp>
#include <cmath>

#include "force_loop.hpp" // dem/src: ThreadWork, the engine's private sharing of the grains
#include "test_helpers.hpp"

using namespace chute;
using test::operator+;

namespace {

dem::Simulation make(const dem::Scene& s) {
  return dem::Simulation(s, dem::derive_contacts(s), dem::make_initial_packing(s));
}

// A confined chute with side walls, sheared fast enough to rebuild the list often and to keep
// sliding and sticking contacts alive: every path (pairs, base, both walls, history) is used.
dem::Scene chute_scene(int threads) {
  return test::scene({"geometry.length=8", "geometry.width=7", "geometry.holdup=3",
                      "geometry.angle_deg=30", "initial.speed=1.5", "contact.stiffness=2e4",
                      "run.threads=" + std::to_string(threads)});
}

double worst_difference(const dem::Simulation& a, const dem::Simulation& b) {
  const auto &pa = a.particles(), &pb = b.particles();
  const double L = a.scene().length;
  double worst = 0;
  for (std::size_t i = 0; i < pa.size(); ++i) {
    const double xa = pa.x[i].x + pa.img_x[i] * L, xb = pb.x[i].x + pb.img_x[i] * L;
    worst = std::max({worst, std::fabs(xa - xb), std::fabs(pa.x[i].y - pb.x[i].y),
                      std::fabs(pa.x[i].z - pb.x[i].z), norm(pa.v[i] - pb.v[i]),
                      norm(pa.w[i] - pb.w[i])});
  }
  return worst;
}

} // namespace

TEST_CASE("the threaded list rebuild gives the serial list, entry for entry, history included",
          "[dem][threads]") {
  const auto s = chute_scene(1);
  auto sim = make(s);
  sim.run(4000); // the lattice has fallen onto the base: springs to carry over
  dem::Particles p1 = sim.particles(), p3 = sim.particles();
  dem::NeighbourList l1 = sim.neighbour_list(), l3 = sim.neighbour_list();
  l1.rebuild(p1, sim.box(), s.skin, true, 1);
  l3.rebuild(p3, sim.box(), s.skin, true, 3);
  REQUIRE(l1.entries.size() == l3.entries.size());
  REQUIRE(l1.offsets == l3.offsets);
  std::size_t carried = 0;
  for (std::size_t e = 0; e < l1.entries.size(); ++e) {
    CHECK(l1.entries[e].j == l3.entries[e].j);
    CHECK(l1.entries[e].kx == l3.entries[e].kx);
    CHECK(l1.history[e].x == l3.history[e].x);
    CHECK(l1.history[e].z == l3.history[e].z);
    carried += norm2(l1.history[e]) > 0;
  }
  CHECK(carried > 10); // the test saw real springs
}

TEST_CASE("the grains are cut into contiguous ranges of about equal work", "[dem][threads]") {
  const auto s = chute_scene(1);
  auto sim = make(s);
  sim.run(4000); // fallen onto the base: dense below, dilute above, as a chute is
  const auto& nl = sim.neighbour_list();
  const std::size_t n = sim.particles().size();
  for (int nt : {2, 3, 5}) {
    dem::ThreadWork w;
    w.prepare(nl, sim.particles(), sim.box(), nt);
    REQUIRE(w.begin.size() == std::size_t(nt) + 1);
    REQUIRE(w.cost.size() == n);
    CHECK(w.begin.front() == 0);
    CHECK(w.begin.back() == n);
    double total = 0, largest = 0;
    for (auto c : w.cost) total += c, largest = std::max(largest, double(c));
    for (int k = 0; k < nt; ++k) {
      REQUIRE(w.begin[k] <= w.begin[k + 1]);
      double work = 0;
      for (std::size_t i = w.begin[k]; i < w.begin[k + 1]; ++i) work += w.cost[i];
      INFO("threads " << nt << ", range " << k);
      CHECK(std::fabs(work - total / nt) <= largest);
      for (std::size_t i = w.begin[k]; i < w.begin[k + 1]; ++i)
        for (std::uint32_t e = nl.offsets[i]; e < nl.offsets[i + 1]; ++e)
          CHECK(nl.entries[e].j < w.reach[k]);
    }
  }
  // Touching pairs and walls cost more than list entries that are apart: the grains filled in
  // first (the bottom layers, on the base and packed) come out with fewer grains per range.
  dem::ThreadWork w;
  w.prepare(nl, sim.particles(), sim.box(), 2);
  CHECK(w.begin[1] < n / 2);
  double total = 0;
  for (auto c : w.cost) total += c;
  CHECK(total > nl.offsets[n] + double(dem::ThreadWork::kGrainCost) * n +
                    double(dem::ThreadWork::kContactCost) * 10); // more than 10 contacts counted
}

TEST_CASE("a thread count repeats itself bit for bit; other counts agree to round-off",
          "[dem][threads][determinism]") {
  auto serial = make(chute_scene(1));
  auto two_a = make(chute_scene(2)), two_b = make(chute_scene(2)), three = make(chute_scene(3));
  const int steps = 3000;
  serial.run(steps);
  two_a.run(steps);
  two_b.run(steps);
  three.run(steps);
  REQUIRE(serial.neighbour_list().rebuild_count > 3); // rebuilds happened on the way
  CHECK(worst_difference(two_a, two_b) == 0.0);
  // Summation order differs between counts; over 3000 steps of a dense flow the round-off stays
  // far below any physical scale (a wrong partner or a lost force would show at 1e-3 and up).
  const double d2 = worst_difference(serial, two_a), d3 = worst_difference(serial, three);
  INFO("serial vs 2 threads " << d2 << ", vs 3 threads " << d3);
  CHECK(d2 < 1e-9);
  CHECK(d3 < 1e-9);
  CHECK(serial.neighbour_list().entries.size() == three.neighbour_list().entries.size());
}

TEST_CASE("threads measure the same wall forces and contacts as one thread", "[dem][threads]") {
  auto one = make(chute_scene(1));
  auto two = make(chute_scene(2));
  one.run(100);
  two.run(100);
  dem::StepTally t1, t2;
  one.step(&t1);
  two.step(&t2);
  CHECK(t1.pair_contacts == t2.pair_contacts);
  CHECK(t1.wall_contacts == t2.wall_contacts);
  REQUIRE(t1.wall_contacts > 0);
  for (int w = 0; w < 3; ++w) {
    CHECK(t1.wall_force[w].x == Approx(t2.wall_force[w].x).epsilon(1e-9).margin(1e-9));
    CHECK(t1.wall_force[w].y == Approx(t2.wall_force[w].y).epsilon(1e-9).margin(1e-9));
    CHECK(t1.wall_force[w].z == Approx(t2.wall_force[w].z).epsilon(1e-9).margin(1e-9));
  }
  CHECK(t1.dissipated == Approx(t2.dissipated).epsilon(1e-9));
}
