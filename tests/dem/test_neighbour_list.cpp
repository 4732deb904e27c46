// The Verlet list against the brute-force one: every pair within r_i + r_j + skin, through
// every periodic image, exactly once, and nothing else. The cells only decide which candidates
// are tested, so the cases aim at the cells' edges: grains a little outside the box (pressed
// into a wall or the base, across the seam), grains far above the bed (the open top: the z
// cells are unbounded and clamped at +-2e9), per-grain sizes, the fewest cells a period may
// have (3), and a wide sparse box, whose columns the list coarsens to bound its index.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>
#include <random>
#include <set>
#include <tuple>

#include "chute/dem/neighbour_list.hpp"
#include "wide_list_checks.hpp"

using namespace chute;

namespace {

using Entry = test::WideEntry; // i, j, sx, sy
using test::brute_force;

/// Rebuilds the list (which wraps the positions) and compares it with the brute-force list of
/// the wrapped positions; also each entry's unwrapped image index and the order within a grain.
void check(dem::Particles p, const dem::Periodicity& box, double skin, std::size_t min_pairs) {
  dem::NeighbourList nl;
  nl.rebuild(p, box, skin, true, 1);
  const std::set<Entry> expected = brute_force(p, box, skin);
  std::set<Entry> listed;
  std::size_t duplicates = 0, bad_image = 0, unordered = 0;
  for (std::uint32_t i = 0; i < p.size(); ++i)
    for (std::uint32_t e = nl.offsets[i]; e < nl.offsets[i + 1]; ++e) {
      const dem::PairEntry& en = nl.entries[e];
      duplicates += !listed.insert({i, en.j, en.sx, en.sy}).second;
      bad_image += en.kx != en.sx - p.img_x[en.j] + p.img_x[i];
      if (e > nl.offsets[i]) unordered += !dem::entry_less(nl.entries[e - 1], en);
    }
  CHECK(duplicates == 0);
  CHECK(bad_image == 0);
  CHECK(unordered == 0);
  CHECK(expected.size() >= min_pairs); // the case has pairs to find
  std::size_t missing = 0, extra = 0;
  for (const Entry& q : expected) missing += !listed.count(q);
  for (const Entry& q : listed) extra += !expected.count(q);
  CHECK(missing == 0);
  CHECK(extra == 0);
  CHECK(nl.history.size() == nl.entries.size());
  // Threads make the same list, entry for entry.
  dem::Particles q = p;
  dem::NeighbourList threaded;
  threaded.rebuild(q, box, skin, true, 3);
  CHECK(threaded.offsets == nl.offsets);
  REQUIRE(threaded.entries.size() == nl.entries.size());
  CHECK(std::memcmp(threaded.entries.data(), nl.entries.data(),
                    nl.entries.size() * sizeof(dem::PairEntry)) == 0); // 12 bytes, no padding
}

/// n grains at random in [0, L) x [0, W) x [0, top), radii in [r_lo, r_hi].
dem::Particles random_bed(std::size_t n, double L, double W, double top, double r_lo, double r_hi,
                          unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  dem::Particles p;
  for (std::size_t k = 0; k < n; ++k) {
    const double r = r_lo + (r_hi - r_lo) * u(rng);
    p.add(std::int64_t(k), {L * u(rng), W * u(rng), top * u(rng)}, r, 1.0);
  }
  return p;
}

/// Touching pairs (closer than r_i + r_j, periodic in x with period L) that `nl` does not list,
/// by brute force; `touching` counts the touching pairs seen.
std::size_t unlisted_touching(const dem::Particles& p, const dem::NeighbourList& nl, double L,
                              std::size_t& touching) {
  std::size_t missing = 0;
  for (std::uint32_t i = 0; i < p.size(); ++i)
    for (std::uint32_t j = 0; j < i; ++j) {
      double dx = p.x[i].x - p.x[j].x;
      dx -= L * std::round(dx / L);
      const dem::Vec3 d{dx, p.x[i].y - p.x[j].y, p.x[i].z - p.x[j].z};
      const double cut = p.r[i] + p.r[j];
      if (norm2(d) >= cut * cut) continue;
      ++touching;
      bool listed = false;
      for (std::uint32_t e = nl.offsets[i]; e < nl.offsets[i + 1] && !listed; ++e)
        listed = nl.entries[e].j == j;
      missing += !listed;
    }
  return missing;
}

/// Grains just outside the box and far above it, each with a partner within reach.
void add_edge_grains(dem::Particles& p, double L, double W) {
  std::int64_t id = std::int64_t(p.size());
  const auto pair = [&](dem::Vec3 a, dem::Vec3 b) {
    p.add(id++, a, 0.5, 1.0);
    p.add(id++, b, 0.5, 1.0);
  };
  pair({0.5 * L, -0.02, 0.6}, {0.5 * L + 0.3, 0.9, 0.7});             // pressed into the wall y = 0
  pair({0.3 * L, W + 0.02, 0.6}, {0.3 * L, W - 1.05, 0.5});           // ... and y = W
  pair({0.7 * L, 0.5 * W, -0.04}, {0.7 * L + 1.1, 0.5 * W, 0.2});     // into the base
  pair({-0.3, 0.4 * W, 1.5}, {L - 0.6, 0.4 * W + 0.2, 1.4});          // across the seam, both sides
  pair({L + 0.25, 0.6 * W, 2.5}, {0.8, 0.6 * W, 2.3});                // beyond x = L
  pair({0.2 * L, 0.2 * W, 57.3}, {0.2 * L + 0.4, 0.2 * W, 58.1});     // far above the bed
  pair({0.6 * L, 0.7 * W, 3e9}, {0.6 * L + 0.5, 0.7 * W, 3e9 + 0.6}); // beyond the top z cell
  pair({0.9 * L, 0.1 * W, 2.4e9}, {0.9 * L, 0.1 * W + 0.7, 2.4e9 + 0.9});
}

} // namespace

TEST_CASE("the Verlet list is the brute-force list between side walls", "[dem][list][sanitize]") {
  const double L = 9.0, W = 10.0;
  dem::Particles p = random_bed(700, L, W, 6.0, 0.5, 0.5, 3);
  add_edge_grains(p, L, W);
  check(p, {L, W, false}, 0.2, 2000);
}

TEST_CASE("the Verlet list is the brute-force list, periodic in y and with sizes per grain",
          "[dem][list][sanitize]") {
  const double L = 8.5, W = 7.3;
  dem::Particles p = random_bed(600, L, W, 5.0, 0.35, 0.7, 5);
  add_edge_grains(p, L, W);
  p.x[1].y = -0.15; // across the y seam: wrapped by the rebuild
  p.x[2].y = W + 0.1;
  check(p, {L, W, true}, 0.2, 1500);
}

TEST_CASE("the Verlet list is the brute-force list with three cells a period",
          "[dem][list][sanitize]") {
  // cell 2 r_max + skin = 1.2: L = 3.7 and W = 3.65 give 3 cells each, the fewest the scene
  // allows; every neighbour cell is then also a neighbour through the other side.
  const double L = 3.7, W = 3.65;
  dem::Particles p = random_bed(150, L, W, 4.0, 0.5, 0.5, 7);
  check(p, {L, W, true}, 0.2, 200);
}

TEST_CASE("the Verlet list is the brute-force list in a wide sparse box (coarsened columns)",
          "[dem][list][sanitize]") {
  // 2500 x 2500 cells of 1.2 for 300 grains: the list widens its columns to bound the index
  // by the grains; clusters in the corners meet across both seams.
  const double L = 3000.0, W = 3000.0;
  dem::Particles p = random_bed(200, L, W, 3.0, 0.5, 0.5, 11);
  std::mt19937_64 rng(13);
  std::uniform_real_distribution<double> u(-1.5, 1.5);
  std::int64_t id = std::int64_t(p.size());
  for (int k = 0; k < 100; ++k) {
    const double cx = k % 2 ? 0.4 : L - 0.4, cy = k % 4 < 2 ? 0.3 : W - 0.3;
    p.add(id++, {std::fmod(cx + u(rng) + L, L), std::fmod(cy + u(rng) + W, W), 1.5 + u(rng)}, 0.5,
          1.0);
  }
  check(p, {L, W, true}, 0.2, 100);
}

// The rebuild criterion in a sheared bed (v_x = shear z, a thermal spread on every component),
// stepped ballistically: after every step each touching pair (through any image) is in the
// list, and the slab-by-slab test rebuilds far less often than one streamwise shift for the
// whole bed would (the base and the top move apart by the skin within a few steps).
TEST_CASE("a sheared bed keeps every touching pair listed with fewer rebuilds", "[dem][list]") {
  const double L = 9.0, W = 10.0, skin = 0.2, dt = 2e-3, shear = 2.0, spread = 0.3;
  const dem::Periodicity box{L, W, false};
  dem::Particles p = random_bed(900, L, W, 12.0, 0.5, 0.5, 11);
  std::mt19937_64 rng(5);
  std::normal_distribution<double> g(0.0, spread);
  for (std::size_t i = 0; i < p.size(); ++i) p.v[i] = {shear * p.x[i].z + g(rng), g(rng), g(rng)};
  dem::Particles q = p; // stepped with one shift for the whole bed
  dem::NeighbourList nl, whole;
  nl.rebuild(p, box, skin, true, 1);
  whole.rebuild(q, box, skin, true, 1);
  std::size_t rebuilds = 0, whole_rebuilds = 0, missing = 0, touching = 0;
  const long n = static_cast<long>(p.size());
  for (int step = 0; step < 400; ++step) {
    for (std::size_t i = 0; i < p.size(); ++i) p.x[i] += dt * p.v[i], q.x[i] += dt * q.v[i];
    if (nl.needs_rebuild(p)) nl.rebuild(p, box, skin, true, 1), ++rebuilds;
    const auto disp = [&](long i) { return q.x[i] - whole.x_at_rebuild[i]; };
    if (!dem::within_shifted(n, disp, 0.25 * skin * skin, false, 1))
      whole.rebuild(q, box, skin, true, 1), ++whole_rebuilds;
    missing += unlisted_touching(p, nl, L, touching);
  }
  INFO("rebuilds " << rebuilds << ", with one shift " << whole_rebuilds);
  CHECK(touching > 10000);
  CHECK(missing == 0);
  CHECK(rebuilds > 0);
  CHECK(2 * rebuilds < whole_rebuilds);
}

namespace {
/// Rows of grain pairs whose members move as plugs in opposite directions along x, each pair
/// 1.21 D apart at the start (x offset 0.75, (y, z) offset `dyz`): each cell alone never moves
/// apart, the pair of cells does. Returns the touching pairs missing from the list, summed over
/// the steps.
std::size_t missed_in_sliding_rows(dem::Vec3 a, dem::Vec3 dyz, std::size_t& touching) {
  const double L = 9.0, W = 10.0, skin = 0.2, dt = 2e-3;
  const dem::Periodicity box{L, W, false};
  dem::Particles p;
  for (int k = 0; k < 6; ++k) {
    p.add(2 * k, {a.x + 1.5 * k, a.y, a.z}, 0.5, 1.0);
    p.add(2 * k + 1, {a.x + 1.5 * k + 0.75, a.y + dyz.y, a.z + dyz.z}, 0.5, 1.0);
    p.v[2 * k] = {1.0, 0.0, 0.0};
    p.v[2 * k + 1] = {-1.0, 0.0, 0.0};
  }
  dem::NeighbourList nl;
  nl.rebuild(p, box, skin, true, 1);
  CHECK(nl.entries.empty()); // 1.21 D apart: nothing within the cut-off 1.2
  std::size_t missing = 0;
  for (int step = 0; step < 600; ++step) {
    for (std::size_t i = 0; i < p.size(); ++i) p.x[i] += dt * p.v[i];
    if (nl.needs_rebuild(p)) nl.rebuild(p, box, skin, true, 1);
    missing += unlisted_touching(p, nl, L, touching);
  }
  return missing;
}
} // namespace

// Cells are a list cell (1.2 D) wide in y and z: rows one cell apart in z, one apart in y, and
// one apart in both (the corner neighbours) meet 0.95 D apart. A test of each cell alone, or
// without the corners, would miss such contacts.
TEST_CASE("rows of neighbouring cells sliding past each other are relisted before they touch",
          "[dem][list]") {
  std::size_t touching = 0;
  CHECK(missed_in_sliding_rows({0, 5.0, 0.7}, {0, 0, 0.95}, touching) == 0); // rows 0 and 1
  CHECK(touching > 500);
  touching = 0;
  CHECK(missed_in_sliding_rows({0, 4.3, 3.0}, {0, 0.95, 0}, touching) == 0); // columns 3, 4
  CHECK(touching > 500);
  touching = 0;
  CHECK(missed_in_sliding_rows({0, 1.0, 1.0}, {0, 0.67, 0.67}, touching) == 0); // a corner
  CHECK(touching > 500);
  touching = 0;
  CHECK(missed_in_sliding_rows({0, 1.0, 1.67}, {0, 0.67, -0.67}, touching) == 0); // the other
  CHECK(touching > 500);
}

// A confined flow: v_x grows from the side walls to the centre, so one shift for the whole bed,
// or one per height, sees the walls and the centre move apart.
TEST_CASE("a bed sheared across its width keeps every touching pair listed with fewer rebuilds",
          "[dem][list]") {
  const double L = 9.0, W = 10.0, skin = 0.2, dt = 2e-3;
  const dem::Periodicity box{L, W, false};
  dem::Particles p = random_bed(900, L, W, 12.0, 0.5, 0.5, 13);
  std::mt19937_64 rng(9);
  std::normal_distribution<double> g(0.0, 0.3);
  for (std::size_t i = 0; i < p.size(); ++i)
    p.v[i] = {4.0 * std::min(p.x[i].y, W - p.x[i].y) + g(rng), g(rng), g(rng)};
  dem::Particles q = p;
  dem::NeighbourList nl, whole;
  nl.rebuild(p, box, skin, true, 1);
  whole.rebuild(q, box, skin, true, 1);
  std::size_t rebuilds = 0, whole_rebuilds = 0, missing = 0, touching = 0;
  const long n = static_cast<long>(p.size());
  for (int step = 0; step < 300; ++step) {
    for (std::size_t i = 0; i < p.size(); ++i) p.x[i] += dt * p.v[i], q.x[i] += dt * q.v[i];
    if (nl.needs_rebuild(p)) nl.rebuild(p, box, skin, true, 1), ++rebuilds;
    const auto disp = [&](long i) { return q.x[i] - whole.x_at_rebuild[i]; };
    if (!dem::within_shifted(n, disp, 0.25 * skin * skin, false, 1))
      whole.rebuild(q, box, skin, true, 1), ++whole_rebuilds;
    missing += unlisted_touching(p, nl, L, touching);
  }
  INFO("rebuilds " << rebuilds << ", with one shift " << whole_rebuilds);
  CHECK(nl.drift_columns == 9); // ceil(10 / 1.2)
  CHECK(touching > 10000);
  CHECK(missing == 0);
  CHECK(3 * rebuilds < 2 * whole_rebuilds); // 31 and 60 when written
}
