#pragma once
// Shared by the list tests (test_neighbour_list.cpp, test_wide_list.cpp, test_wide_sweep.cpp):
// the brute-force pair search, a dilated sheared bed, and a run of it checked at every rebuild.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>
#include <random>
#include <set>
#include <tuple>

#include "chute/dem/neighbour_list.hpp"

namespace chute::test {

using WideEntry = std::tuple<std::uint32_t, std::uint32_t, int, int>; // i, j, sx, sy

inline std::set<WideEntry> brute_force(const dem::Particles& p, const dem::Periodicity& box,
                                       double skin) {
  std::set<WideEntry> out;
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

inline std::set<WideEntry> listed(const dem::NeighbourList& nl) {
  std::set<WideEntry> out;
  for (std::uint32_t i = 0; i + 1 < nl.offsets.size(); ++i)
    for (std::uint32_t e = nl.offsets[i]; e < nl.offsets[i + 1]; ++e)
      out.insert({i, nl.entries[e].j, nl.entries[e].sx, nl.entries[e].sy});
  return out;
}

inline bool same_list(const dem::NeighbourList& a, const dem::NeighbourList& b) {
  if (a.offsets != b.offsets || a.entries.size() != b.entries.size() ||
      a.history.size() != b.history.size())
    return false;
  return std::memcmp(a.entries.data(), b.entries.data(),
                     a.entries.size() * sizeof(dem::PairEntry)) == 0 && // 12 bytes, no padding
         std::memcmp(a.history.data(), b.history.data(), a.history.size() * sizeof(dem::Vec3)) == 0;
}

/// A dilated flowing bed: a dense layer at the base, a dilute gas above it up to `top`, moving
/// as a sheared plug along x (v_x = shear z) with a thermal spread growing with height and a
/// few grains ten times faster, in any direction; radii in [r_lo, r_hi].
inline dem::Particles flowing_bed(double L, double W, double top, double r_lo, double r_hi,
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
    p.v.back() = {3.0 * z + fast * spread * g(rng), fast * spread * g(rng), fast * spread * g(rng)};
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
inline std::uint64_t follow(dem::Particles p, const dem::Periodicity& box, double skin, int steps,
                            int every, int threads, std::uint64_t& rebuilds,
                            double sweep_reach = 0) {
  const double dt = 2e-3;
  dem::Particles q = p;
  dem::NeighbourList wide, plain;
  plain.wide_margin = 0;
  wide.wide.sweep_reach = sweep_reach;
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

} // namespace chute::test
