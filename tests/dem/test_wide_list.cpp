// The list selected from the wide list (wide_list.hpp) is the list a cell search makes, entry for
// entry, and so the brute-force list: checked at every step of dilated, sheared beds with fast
// grains, across the periodic seam in x (and y), against side walls and the base, with one and
// with three threads; and a run with the wide list has the bits of a run without.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>
#include <random>
#include <set>
#include <tuple>

#include "chute/dem/neighbour_list.hpp"
#include "test_helpers.hpp"
#include "wide_list_checks.hpp"

using namespace chute;

using test::brute_force;
using test::flowing_bed;
using test::follow;
using test::listed;
using test::same_list;

TEST_CASE("the list selected from the wide list is the cell search's, periodic in x and y",
          "[dem][list][wide]") {
  const double L = 9.0, W = 7.0;
  const dem::Periodicity box{L, W, true};
  dem::Particles p = flowing_bed(L, W, 12.0, 0.5, 0.5, 3);
  std::uint64_t rebuilds = 0;
  const std::uint64_t builds = follow(p, box, 0.2, 300, 1000, 1, rebuilds);
  CHECK(rebuilds > 20);
  CHECK(2 * builds < rebuilds); // the wide list was selected from more often than remade
}

TEST_CASE("the list selected from the wide list is the cell search's between side walls",
          "[dem][list][wide]") {
  const double L = 8.0, W = 6.0;
  const dem::Periodicity box{L, W, false};
  dem::Particles p = flowing_bed(L, W, 10.0, 0.45, 0.55, 7);
  // Pressed into the walls and the base, and across the seam, each with a partner in reach.
  std::int64_t id = 100000;
  const auto pair = [&](dem::Vec3 a, dem::Vec3 b, dem::Vec3 v) {
    p.add(id++, a, 0.5, 1.0, v);
    p.add(id++, b, 0.5, 1.0, -v);
  };
  pair({0.5 * L, -0.02, 4.6}, {0.5 * L + 0.3, 0.9, 4.7}, {2.0, 0.1, 0.0});
  pair({0.3 * L, W + 0.02, 5.6}, {0.3 * L, W - 1.05, 5.5}, {-2.0, -0.1, 0.0});
  pair({0.7 * L, 0.5 * W, -0.04}, {0.7 * L + 1.1, 0.5 * W, 0.2}, {1.0, 0.0, 0.3});
  pair({-0.3, 0.4 * W, 6.5}, {L - 0.6, 0.4 * W + 0.2, 6.4}, {5.0, 0.0, 0.0});
  std::uint64_t rebuilds = 0;
  const std::uint64_t builds = follow(p, box, 0.2, 300, 1000, 1, rebuilds);
  CHECK(rebuilds > 20);
  CHECK(2 * builds < rebuilds);
}

TEST_CASE("the wide list gives the same list at every rebuild, with threads and a wider skin",
          "[dem][list][wide][threads]") {
  const double L = 6.0, W = 6.0; // five cells a period at skin 0.2, three at the wide skin
  const dem::Periodicity box{L, W, true};
  dem::Particles p = flowing_bed(L, W, 14.0, 0.4, 0.6, 11);
  std::uint64_t rebuilds = 0;
  follow(p, box, 0.2, 200, 1, 3, rebuilds); // a rebuild at every step
  CHECK(rebuilds == 201);
  follow(p, box, 0.5, 200, 7, 1, rebuilds);
}

TEST_CASE("a grain far from its place at the wide list's build has its pairs found anew",
          "[dem][list][wide]") {
  const double L = 9.0, W = 7.0;
  const dem::Periodicity box{L, W, true};
  dem::Particles p = flowing_bed(L, W, 8.0, 0.5, 0.5, 5);
  dem::NeighbourList nl;
  nl.rebuild(p, box, 0.2, true, 1);
  CHECK(nl.wide.build_count == 1);
  nl.rebuild(p, box, 0.2, true, 1); // nothing moved: selected
  CHECK(nl.wide.build_count == 1);
  const std::size_t far_one = p.size() - 3; // the bed holds 163 grains
  REQUIRE(far_one > 100);
  p.x[17] = p.x[far_one]; // a jump (a grain put elsewhere): a mover, its pairs found by a search
  p.x[17].z += 1.0;
  nl.rebuild(p, box, 0.2, true, 1);
  CHECK(nl.wide.build_count == 1);
  CHECK(listed(nl) == brute_force(p, box, 0.2));
  // A jump across the seam next to a grain of higher number: the mover is the lower grain, so
  // its partner lists it through the image +1 that the mover sees as -1.
  std::size_t hi = p.size() - 1;
  while (hi > 100 && !(p.x[hi].x > L - 0.9)) --hi;
  REQUIRE(hi > 100);
  p.x[2] = {p.x[hi].x + 0.95 - L, p.x[hi].y, p.x[hi].z};
  nl.rebuild(p, box, 0.2, true, 1);
  CHECK(nl.wide.build_count == 1);
  CHECK(listed(nl).count({std::uint32_t(hi), 2u, 1, 0}) == 1);
  CHECK(listed(nl) == brute_force(p, box, 0.2));
  for (std::size_t i = 0; i < p.size(); ++i) p.x[i].z += 0.4; // every grain a mover: made anew
  REQUIRE(p.size() > dem::WideList::kMaxMovers);
  nl.rebuild(p, box, 0.2, true, 1);
  CHECK(nl.wide.build_count == 2);
  CHECK(listed(nl) == brute_force(p, box, 0.2));
  p.r[3] = 0.55; // another grain: the list is made anew for it
  nl.rebuild(p, box, 0.2, true, 1);
  CHECK(nl.wide.build_count == 3);
  p.x[5].z = std::nan(""); // the tripwire's case: made anew, never selected from NaN
  nl.rebuild(p, box, 0.2, true, 1);
  CHECK(nl.wide.build_count == 4);
}

TEST_CASE("a run selecting from the wide list has the bits of a run searching the cells",
          "[dem][list][wide]") {
  const dem::Scene s = test::scene({"geometry.length=8", "geometry.width=7", "geometry.holdup=3",
                                    "geometry.angle_deg=30", "initial.speed=1.5",
                                    "contact.stiffness=2e4", "run.threads=1"});
  dem::Simulation a(s, dem::derive_contacts(s), dem::make_initial_packing(s));
  a.run(1500); // fallen onto the base and flowing: contacts with springs
  dem::EngineState plain = a.save_state();
  plain.list.wide_margin = 0;
  dem::Simulation b(s, dem::derive_contacts(s), dem::make_initial_packing(s));
  b.load_state(plain);
  const std::uint64_t r0 = a.neighbour_list().rebuild_count;
  const std::uint64_t b0 = b.neighbour_list().wide.build_count;
  a.run(2500);
  b.run(2500);
  CHECK(a.neighbour_list().rebuild_count - r0 > 10);
  CHECK(a.neighbour_list().wide.build_count < a.neighbour_list().rebuild_count);
  CHECK(b.neighbour_list().wide.build_count == b0); // b searched the cells at every rebuild
  const dem::Particles &pa = a.particles(), &pb = b.particles();
  REQUIRE(pa.size() == pb.size());
  CHECK(std::memcmp(pa.x.data(), pb.x.data(), pa.size() * sizeof(dem::Vec3)) == 0);
  CHECK(std::memcmp(pa.v.data(), pb.v.data(), pa.size() * sizeof(dem::Vec3)) == 0);
  CHECK(std::memcmp(pa.w.data(), pb.w.data(), pa.size() * sizeof(dem::Vec3)) == 0);
  CHECK(same_list(a.neighbour_list(), b.neighbour_list()));
}
