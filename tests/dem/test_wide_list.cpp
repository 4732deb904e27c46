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

using namespace chute;

namespace {

using Entry = std::tuple<std::uint32_t, std::uint32_t, int, int>; // i, j, sx, sy

std::set<Entry> brute_force(const dem::Particles& p, const dem::Periodicity& box, double skin) {
  std::set<Entry> out;
  for (std::uint32_t i = 0; i < p.size(); ++i)
    for (std::uint32_t j = 0; j < i; ++j)
      for (int sx = -1; sx <= 1; ++sx)
        for (int sy = box.periodic_y ? -1 : 0; sy <= (box.periodic_y ? 1 : 0); ++sy) {
          const dem::Vec3 xj{p.x[j].x + sx * box.length, p.x[j].y + sy * box.width, p.x[j].z};
          const double cut = p.r[i] + p.r[j] + skin;
          if (norm2(p.x[i] - xj) < cut * cut) out.insert({i, j, sx, sy});
        }
  return out;
}

std::set<Entry> listed(const dem::NeighbourList& nl) {
  std::set<Entry> out;
  for (std::uint32_t i = 0; i + 1 < nl.offsets.size(); ++i)
    for (std::uint32_t e = nl.offsets[i]; e < nl.offsets[i + 1]; ++e)
      out.insert({i, nl.entries[e].j, nl.entries[e].sx, nl.entries[e].sy});
  return out;
}

bool same_list(const dem::NeighbourList& a, const dem::NeighbourList& b) {
  if (a.offsets != b.offsets || a.entries.size() != b.entries.size() ||
      a.history.size() != b.history.size())
    return false;
  return std::memcmp(a.entries.data(), b.entries.data(),
                     a.entries.size() * sizeof(dem::PairEntry)) == 0 && // 12 bytes, no padding
         std::memcmp(a.history.data(), b.history.data(), a.history.size() * sizeof(dem::Vec3)) ==
             0;
}

/// A dilated flowing bed: a dense layer at the base, a dilute gas above it up to `top`, moving
/// as a sheared plug along x (v_x = shear z) with a thermal spread growing with height and a
/// few grains ten times faster, in any direction; radii in [r_lo, r_hi].
dem::Particles flowing_bed(double L, double W, double top, double r_lo, double r_hi,
                           unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::normal_distribution<double> g(0.0, 1.0);
  dem::Particles p;
  std::int64_t id = 0;
  const auto add = [&](double z) {
    const double r = r_lo + (r_hi - r_lo) * u(rng);
    p.add(id++, {L * u(rng), W * u(rng), z}, r, 1.0);
    const double spread = 0.3 + 0.3 * z, fast = u(rng) < 0.02 ? 10.0 : 1.0;
    p.v.back() = {3.0 * z + fast * spread * g(rng), fast * spread * g(rng),
                  fast * spread * g(rng)};
  };
  const std::size_t dense = std::size_t(0.9 * L * W * 2.0), gas = std::size_t(0.1 * L * W * top);
  for (std::size_t k = 0; k < dense; ++k) add(0.5 + 2.0 * u(rng));
  for (std::size_t k = 0; k < gas; ++k) add(2.5 + (top - 2.5) * u(rng));
  return p;
}

/// Steps a bed by straight lines for `steps` steps, rebuilding at every step where the list's
/// criterion asks (and at every `every`-th step regardless) both a list with the wide list and
/// one made by the cell search alone, which must agree entry for entry, springs included, and
/// with the brute-force list; every touching pair has a spring set after each rebuild, so the
/// carrying over is compared too. Returns the wide list's builds; `rebuilds` gets the list's.
std::uint64_t follow(dem::Particles p, const dem::Periodicity& box, double skin, int steps,
                     int every, int threads, std::uint64_t& rebuilds) {
  const double dt = 2e-3;
  dem::Particles q = p;
  dem::NeighbourList wide, plain;
  plain.wide_margin = 0;
  REQUIRE(wide.wide_margin > 0);
  std::size_t mismatched = 0, wrong = 0, spring = 0;
  rebuilds = 0;
  for (int step = 0; step <= steps; ++step) {
    if (step > 0)
      for (std::size_t i = 0; i < p.size(); ++i) p.x[i] += dt * p.v[i], q.x[i] += dt * q.v[i];
    const bool due = step == 0 || step % every == 0 || wide.needs_rebuild(p, threads);
    if (!due) continue;
    wide.rebuild(p, box, skin, true, threads);
    plain.rebuild(q, box, skin, true, 1);
    ++rebuilds;
    mismatched += !same_list(wide, plain);
    if (step % 25 == 0) wrong += listed(wide) != brute_force(p, box, skin);
    // Springs on the touching entries, the same in both, to be carried by the next rebuild.
    for (std::uint32_t i = 0; i < p.size(); ++i)
      for (std::uint32_t e = wide.offsets[i]; e < wide.offsets[i + 1]; ++e) {
        const dem::PairEntry& en = wide.entries[e];
        const dem::Vec3 xj{p.x[en.j].x + en.sx * box.length, p.x[en.j].y + en.sy * box.width,
                           p.x[en.j].z};
        const double cut = p.r[i] + p.r[en.j];
        if (norm2(p.x[i] - xj) < cut * cut) {
          const dem::Vec3 h{1e-3 * (i + 1), 1e-3 * (en.j + 1), double(step)};
          wide.history[e] = plain.history[e] = h;
          ++spring;
        }
      }
  }
  INFO("list rebuilds " << rebuilds << ", wide list builds " << wide.wide.build_count);
  CHECK(mismatched == 0);
  CHECK(wrong == 0);
  CHECK(spring > 1000); // there were contacts whose springs the rebuilds carried
  return wide.wide.build_count;
}

} // namespace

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
  p.x[17] = p.x[400]; // a jump (a grain put elsewhere): a mover, its pairs found by testing
  p.x[17].z += 1.0;
  nl.rebuild(p, box, 0.2, true, 1);
  CHECK(nl.wide.build_count == 1);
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
