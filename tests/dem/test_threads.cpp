// Threads share the work, not the physics: the list is the serial one entry for entry, and every
// thread count gives the serial run's bits (each sum has one order, whoever computes it).
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <omp.h>
#include <optional>

#include "force_loop_work.hpp" // dem/src: ThreadWork, the engine's private sharing of the grains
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

TEST_CASE("the blocks cover the grains in order, the same for any thread count; the ranges follow "
          "the threads' speeds",
          "[dem][threads]") {
  const auto s = chute_scene(1);
  auto sim = make(s);
  sim.run(4000); // fallen onto the base: dense below, dilute above, as a chute is
  const auto& nl = sim.neighbour_list();
  const std::size_t n = sim.particles().size();
  dem::ThreadWork one, three;
  one.prepare(nl, n, 1);
  three.prepare(nl, n, 3);
  CHECK(one.blocks == three.blocks); // the cut into blocks does not depend on the threads
  REQUIRE(three.blocks.front() == 0);
  REQUIRE(three.blocks.back() == n);
  const std::size_t nb = three.block_count();
  CHECK(nb >= n / dem::ThreadWork::kBlockGrains);
  for (std::size_t b = 0; b < nb; ++b) {
    const std::size_t i0 = three.blocks[b], i1 = three.blocks[b + 1];
    REQUIRE(i0 < i1);
    CHECK(i1 - i0 <= dem::ThreadWork::kBlockGrains);
    CHECK((i1 - i0 == 1 || nl.offsets[i1] - nl.offsets[i0] <= dem::ThreadWork::kBlockEntries));
  }
  // Equal speeds: ranges of equal weight, to within one block.
  const auto range_weight = [&](const dem::ThreadWork& w, int k) {
    double sum = 0;
    for (std::size_t b = w.cut[k]; b < w.cut[k + 1]; ++b) sum += w.weight[b];
    return sum;
  };
  double total = 0, largest = 0;
  for (double w : three.weight) total += w, largest = std::max(largest, w);
  REQUIRE(three.cut.size() == 4);
  CHECK(three.cut.front() == 0);
  CHECK(three.cut.back() == nb);
  for (int k = 0; k < 3; ++k) CHECK(std::fabs(range_weight(three, k) - total / 3) <= largest);
  // Thread 0 took twice as long as the others for its range: it is given less.
  three.seconds = {2.0, 1.0, 1.0};
  for (int r = 0; r < 20; ++r) {
    const double w0 = range_weight(three, 0), w1 = range_weight(three, 1),
                 w2 = range_weight(three, 2);
    three.seconds = {2.0 * w0 / (total / 3), w1 / (total / 3), w2 / (total / 3)};
    three.rebalance();
  }
  CHECK(range_weight(three, 0) == Approx(total / 5).margin(2 * largest)); // speeds 1 : 2 : 2
  CHECK(range_weight(three, 1) == Approx(2 * total / 5).margin(2 * largest));
}

TEST_CASE("every thread count gives the serial run bit for bit", "[dem][threads][determinism]") {
  auto serial = make(chute_scene(1));
  auto two = make(chute_scene(2)), three = make(chute_scene(3)), five = make(chute_scene(5));
  const int steps = 3000;
  serial.run(steps);
  two.run(steps);
  three.run(steps);
  five.run(steps);
  REQUIRE(serial.neighbour_list().rebuild_count > 3); // rebuilds happened on the way
  // A wrong partner, a lost reaction or a sum in another order would show here: the flow is
  // dense and chaotic, so one flipped bit grows to ~1e-3 within these steps.
  CHECK(worst_difference(serial, two) == 0.0);
  CHECK(worst_difference(serial, three) == 0.0);
  CHECK(worst_difference(serial, five) == 0.0);
}

TEST_CASE("fewer OpenMP threads than run.threads give the serial run bit for bit",
          "[dem][threads][determinism]") {
  // A thread limit (OMP_THREAD_LIMIT), or a run started inside another parallel region, gives
  // each of the engine's regions fewer threads than its ranges: the threads there must take
  // the missing ranges. Inside an outer region with nesting off, every inner region has one
  // thread. The list rebuild once made only the first thread's part, and lost the rest of the
  // list (V_L 0.132 instead of 0.103 on the bench scene after 3000 steps).
  auto serial = make(chute_scene(1));
  const int steps = 1500;
  serial.run(steps);
  const int levels = omp_get_max_active_levels();
  for (const int threads : {2, 3}) {
    INFO(threads << " ranges on one thread");
    std::optional<dem::Simulation> limited;
    omp_set_max_active_levels(1);
#pragma omp parallel num_threads(2)
#pragma omp single
    {
      const auto s = chute_scene(threads);
      limited.emplace(s, dem::derive_contacts(s), dem::make_initial_packing(s));
      limited->run(steps); // nothing may throw out of the region: the checks come after it
    }
    omp_set_max_active_levels(levels);
    REQUIRE(limited->threads() == threads);
    REQUIRE(limited->neighbour_list().rebuild_count == serial.neighbour_list().rebuild_count);
    CHECK(limited->neighbour_list().entries.size() == serial.neighbour_list().entries.size());
    CHECK(worst_difference(serial, *limited) == 0.0);
  }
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
  for (int w = 0; w < 3; ++w) { // summed per block, in block order: the same bits
    CHECK(t1.wall_force[w].x == t2.wall_force[w].x);
    CHECK(t1.wall_force[w].y == t2.wall_force[w].y);
    CHECK(t1.wall_force[w].z == t2.wall_force[w].z);
  }
  CHECK(t1.dissipated == t2.dissipated);
  CHECK(t1.elastic_energy == t2.elastic_energy);
}
