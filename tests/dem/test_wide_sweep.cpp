// The sheared frame of the wide list (wide_list.hpp): the swept cell search lists exactly the
// pairs a brute-force search of every pair's swept segment finds, and a wide list built with a
// sweep gives, at every rebuild of a sheared bed, the list of the cell search (and so the
// brute-force list), while being made anew less often than one without.
#include <catch2/catch.hpp>
#include <cmath>
#include <random>
#include <set>
#include <tuple>

#include "cell_search.hpp"
#include "chute/dem/neighbour_list.hpp"
#include "wide_list_checks.hpp"

using namespace chute;

namespace {

/// Every pair j < i, through each image within one period, whose x separation along
/// x_i - x_j + lambda (dx_i - dx_j), lambda in [0, 1], comes within r_i + r_j + skin.
std::set<test::WideEntry> swept_brute_force(const dem::Particles& p, const dem::Periodicity& box,
                                            double skin, const std::vector<double>& dx) {
  std::set<test::WideEntry> out;
  for (std::uint32_t i = 0; i < p.size(); ++i)
    for (std::uint32_t j = 0; j < i; ++j)
      for (int sx = -1; sx <= 1; ++sx)
        for (int sy = box.periodic_y ? -1 : 0; sy <= (box.periodic_y ? 1 : 0); ++sy) {
          const dem::Vec3 xj{p.x[j].x + sx * box.length, p.x[j].y + sy * box.width, p.x[j].z};
          dem::Vec3 d = p.x[i] - xj;
          const double a = d.x, b = d.x + (dx[i] - dx[j]);
          d.x = a * b <= 0 ? 0.0 : std::min(std::abs(a), std::abs(b));
          const double cut = p.r[i] + skin + p.r[j];
          if (norm2(d) < cut * cut) out.insert({i, j, sx, sy});
        }
  return out;
}

std::set<test::WideEntry> entries_of(const std::vector<std::uint32_t>& offsets,
                                     const std::vector<dem::PairEntry>& entries) {
  std::set<test::WideEntry> out;
  for (std::uint32_t i = 0; i + 1 < offsets.size(); ++i)
    for (std::uint32_t e = offsets[i]; e < offsets[i + 1]; ++e)
      out.insert({i, entries[e].j, entries[e].sx, entries[e].sy});
  return out;
}

/// Grains at random in [0, L) x [0, W) x [0, top), radii in [0.4, 0.6].
dem::Particles scattered(double L, double W, double top, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  dem::Particles p;
  const std::size_t n = std::size_t(0.5 * L * W * top);
  for (std::size_t k = 0; k < n; ++k)
    p.add(std::int64_t(k), {L * u(rng), W * u(rng), top * u(rng)}, 0.4 + 0.2 * u(rng), 1.0);
  return p;
}

} // namespace

TEST_CASE("the swept cell search lists every pair whose swept segment comes within reach",
          "[dem][list][wide][sweep]") {
  const double skin = 0.6;
  struct Case {
    dem::Periodicity box;
    double shear; // dx_i = shear z_i (plus a jitter within the reach), so reach = shear cell
    int threads;
  };
  // Shear up to 1.5: the sweep spans up to 1.8 D between neighbours in z, more than a column
  // (1.8 D at skin 0.6) on the periodic box of 9.
  for (const Case& c : {Case{{9.0, 7.0, true}, 0.5, 1}, Case{{9.0, 7.0, true}, 1.5, 3},
                        Case{{8.0, 6.0, false}, 0.8, 2}, Case{{6.0, 6.0, true}, -0.7, 1}}) {
    dem::Particles p = scattered(c.box.length, c.box.width, 6.0, 7);
    const double cell = dem::NeighbourList::cell_size(p, skin);
    std::mt19937_64 rng(3);
    std::uniform_real_distribution<double> u(-0.05, 0.05);
    std::vector<double> dx(p.size());
    for (std::size_t i = 0; i < p.size(); ++i) dx[i] = c.shear * p.x[i].z + u(rng);
    const dem::Sweep sweep{dx.data(), std::abs(c.shear) * cell + 0.1};
    std::vector<std::uint32_t> offsets;
    std::vector<dem::PairEntry> entries;
    dem::cell_search(p, c.box, skin, c.threads, 0, offsets, entries, sweep);
    const auto found = entries_of(offsets, entries), truth = swept_brute_force(p, c.box, skin, dx);
    INFO("shear " << c.shear << ", threads " << c.threads);
    CHECK(found == truth);
    // The sweep lists more than the plain search, which lists a subset of it.
    std::vector<std::uint32_t> o0;
    std::vector<dem::PairEntry> e0;
    dem::cell_search(p, c.box, skin, 1, 0, o0, e0);
    const auto plain = entries_of(o0, e0);
    CHECK(plain == test::brute_force(p, c.box, skin));
    CHECK(plain.size() < found.size());
    CHECK(std::includes(found.begin(), found.end(), plain.begin(), plain.end()));
  }
}

TEST_CASE("a swept wide list gives the cell search's list in a sheared bed and lasts longer",
          "[dem][list][wide][sweep]") {
  const double L = 9.0, W = 7.0;
  const dem::Periodicity box{L, W, true};
  dem::Particles p = test::flowing_bed(L, W, 6.0, 0.45, 0.55, 13);
  // A strong shear (v_x = 3 z) with a weak thermal part: the heights move apart faster than
  // the grains within a height do.
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double shear = 3.0 * p.x[i].z;
    p.v[i] = {shear + 0.1 * (p.v[i].x - shear), 0.1 * p.v[i].y, 0.1 * p.v[i].z};
  }
  std::uint64_t rebuilds = 0, rebuilds0 = 0;
  const double reach = dem::WideList::kSweepReach;
  const std::uint64_t swept = test::follow(p, box, 0.2, 400, 1000, 1, rebuilds, reach);
  const std::uint64_t unswept = test::follow(p, box, 0.2, 400, 1000, 1, rebuilds0);
  CHECK(rebuilds == rebuilds0);
  CHECK(rebuilds > 20);
  INFO("wide lists made: " << swept << " swept, " << unswept << " not");
  CHECK(2 * swept <= unswept);
  // And between side walls, with threads.
  const dem::Periodicity walls{L, W, false};
  test::follow(p, walls, 0.2, 200, 1000, 3, rebuilds, reach);
}
