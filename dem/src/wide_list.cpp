#include "chute/dem/wide_list.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>

#include <omp.h>

#include "cell_search.hpp"
#include "chute/dem/neighbour_list.hpp"

namespace chute::dem {
namespace {

/// Positions and displacements beyond this (D) make holds() fail: up to here the rounding of a
/// displacement (a few units in the last place of the coordinates) stays far inside the margin
/// the test leaves, 1e-9 of (S - s)/2.
constexpr double kFar = 1e4;

/// Calls f(a, c) for every pair of neighbouring drift cells, once each: the cell above, and in
/// the next column the cells beside, below and above (cells_within's neighbours).
template <class F>
void neighbour_cells(int columns, F&& f) {
  for (int iy = 0; iy < columns; ++iy)
    for (int iz = 0; iz < kDriftRows; ++iz) {
      const int c = iy * kDriftRows + iz;
      if (iz + 1 < kDriftRows) f(c, c + 1);
      if (iy + 1 < columns) {
        const int r = c + kDriftRows;
        f(c, r);
        if (iz > 0) f(c, r - 1);
        if (iz + 1 < kDriftRows) f(c, r + 1);
      }
    }
}

/// The grains the list was made for, as far as its pairs depend on them: radii and ids, in order.
std::uint64_t digest(const Particles& p) noexcept {
  std::uint64_t h = 0x9e3779b97f4a7c15ull ^ p.size();
  const auto mix = [&h](std::uint64_t v) { h ^= v + 0x9e3779b97f4a7c15ull + (h << 6) + (h >> 2); };
  for (std::size_t i = 0; i < p.size(); ++i) {
    std::uint64_t r;
    std::memcpy(&r, &p.r[i], sizeof r);
    mix(r);
    mix(static_cast<std::uint64_t>(p.id[i]));
  }
  return h;
}

bool same_box(const Periodicity& a, const Periodicity& b) noexcept {
  return a.length == b.length && a.width == b.width && a.periodic_y == b.periodic_y;
}

} // namespace

void WideList::clear() noexcept {
  offsets.clear();
  sweep.clear();
  entries.clear();
  x0.clear();
  img_x0.clear();
  img_y0.clear();
}

bool WideList::usable(const Particles& p, const Periodicity& b, double list_skin, int threads,
                      std::vector<std::uint32_t>& movers) const {
  movers.clear();
  const std::size_t n = p.size();
  if (offsets.size() != n + 1 || x0.size() != n || !(skin > list_skin) || !same_box(b, box) ||
      digest(p) != grains)
    return false;
  threads = std::max(1, threads);
  // Displacements in the unwrapped coordinates (a grain wrapped since has crossed a period, not
  // moved by one).
  const auto disp = [&](std::size_t i) {
    return p.x[i] - x0[i] +
           Vec3{double(p.img_x[i] - img_x0[i]) * box.length,
                double(p.img_y[i] - img_y0[i]) * box.width, 0.0};
  };
  const auto cell_of = [&](std::size_t i) { return drift_cell(x0[i].y, x0[i].z, cell, columns); };
  // Each cell's mean streamwise displacement: any c_a serves the argument, the mean makes few
  // movers. Sums per thread, added in thread order.
  struct Sums {
    std::array<double, kDriftCells> sum{};
    std::array<std::uint32_t, kDriftCells> count{};
    bool far = false;
  };
  std::vector<Sums> part(threads);
#pragma omp parallel num_threads(threads) if (threads > 1)
  {
    const int tid = threads > 1 ? omp_get_thread_num() : 0;
    const int got = threads > 1 ? omp_get_num_threads() : 1;
    for (int k = tid; k < threads; k += got) {
      Sums& m = part[k];
      for (std::size_t i = n * k / threads, i1 = n * (k + 1) / threads; i < i1; ++i) {
        const Vec3 d = disp(i);
        const int c = cell_of(i);
        m.sum[c] += d.x;
        ++m.count[c];
        // NaN fails the comparison, so it counts as far.
        m.far |=
            !(std::abs(d.x) + std::abs(d.y) + std::abs(d.z) < kFar && std::abs(p.x[i].z) < kFar);
      }
    }
  }
  for (int k = 1; k < threads; ++k) {
    for (int c = 0; c < kDriftCells; ++c)
      part[0].sum[c] += part[k].sum[c], part[0].count[c] += part[k].count[c];
    part[0].far |= part[k].far;
  }
  if (part[0].far) return false;
  std::array<double, kDriftCells> shift;
  for (int c = 0; c < kDriftCells; ++c)
    shift[c] = part[0].count[c] ? part[0].sum[c] / part[0].count[c] : 0.0;
  // Per cell a, the largest eps_ab over its occupied neighbours b (cells_within's: above,
  // below, beside, the corners) and itself.
  std::array<double, kDriftCells> spread{};
  // eps_ab: how far c_a - c_b lies from the swept segment [0, sweep_a - sweep_b] (the file's
  // comment); without a sweep, |c_a - c_b|.
  const bool swept = sweep.size() == std::size_t(kDriftCells);
  const auto pair = [&](int a, int c) {
    if (part[0].count[a] && part[0].count[c]) {
      const double v = shift[a] - shift[c], w = swept ? sweep[a] - sweep[c] : 0.0;
      const double g = std::max({0.0, std::min(0.0, w) - v, v - std::max(0.0, w)});
      spread[a] = std::max(spread[a], g), spread[c] = std::max(spread[c], g);
    }
  };
  neighbour_cells(columns, pair);
  // Grain i of cell a is no mover when |d_i - c_a| <= lim_a = (S - s - spread_a)/2, so for two
  // such grains of neighbouring cells d_i - d_j lies within |d_i - c_a| + eps_ab + |c_b - d_j|
  // <= S - s of a point of the swept segment [0, sweep_a - sweep_b] (of 0 without a sweep), less
  // 1e-9, which covers the rounding of these sums and differences (coordinates and sweeps below
  // kFar). Transversely each moved at most lim_a <= (S - s)/2, so two grains within
  // r_i + r_j + s now were less than a cell apart in y and z: in neighbouring cells.
  const std::size_t most_movers = std::max(kMaxMovers, std::size_t(double(n) * kMoverShare));
  for (std::size_t i = 0; i < n; ++i) {
    const int c = cell_of(i);
    const double lim = 0.5 * ((skin - list_skin) - spread[c] - 1e-9);
    Vec3 d = disp(i);
    d.x -= shift[c];
    if (!(lim > 0) || norm2(d) > lim * lim) {
      if (movers.size() == most_movers) return false;
      movers.push_back(std::uint32_t(i));
    }
  }
  return true;
}

bool WideList::mover_pairs(const Particles& p, const Periodicity& b, double list_skin, int threads,
                           const std::vector<std::uint32_t>& movers,
                           std::vector<Extra>& extras) const {
  return mover_search(p, b, list_skin, threads, movers, extras);
}

void WideList::build(const Particles& p, const Periodicity& b, double wide_skin, int threads,
                     std::size_t expected) {
  clear(); // the old wide list is not read again: freed before the new one is made
  skin = wide_skin;
  box = b;
  cell = NeighbourList::cell_size(p, wide_skin);
  columns =
      b.periodic_y ? 1 : std::clamp(static_cast<int>(std::ceil(b.width / cell)), 1, kDriftColumns);
  double reach = 0;
  make_sweep(p, reach);
  std::vector<double> dx;
  Sweep sw;
  if (!sweep.empty()) {
    dx.resize(p.size());
    for (std::size_t i = 0; i < p.size(); ++i)
      dx[i] = sweep[drift_cell(p.x[i].y, p.x[i].z, cell, columns)];
    sw = {dx.data(), reach};
  }
  cell_search(p, b, wide_skin, threads, expected, offsets, entries, sw);
  x0 = p.x;
  img_x0 = p.img_x;
  img_y0 = p.img_y;
  grains = digest(p);
  ++build_count;
}

void WideList::make_sweep(const Particles& p, double& reach) {
  sweep.clear();
  reach = 0;
  if (!(sweep_reach > 0)) return;
  // Each cell's mean v_x, relative to the bed's (only differences matter; this keeps them small).
  std::vector<double> sum(kDriftCells, 0.0);
  std::vector<std::uint32_t> count(kDriftCells, 0);
  double total = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const int c = drift_cell(p.x[i].y, p.x[i].z, cell, columns);
    sum[c] += p.v[i].x;
    ++count[c];
    total += p.v[i].x;
  }
  if (p.size() == 0) return;
  const double mean = total / double(p.size());
  std::vector<double> u(kDriftCells, 0.0);
  for (int c = 0; c < kDriftCells; ++c)
    if (count[c]) u[c] = sum[c] / count[c] - mean;
  // The largest difference of neighbouring occupied cells (usable()'s neighbours).
  const auto largest = [&](const std::vector<double>& f) {
    double g = 0;
    const auto pair = [&](int a, int c) {
      if (count[a] && count[c]) g = std::max(g, std::abs(f[a] - f[c]));
    };
    neighbour_cells(columns, pair);
    return g;
  };
  const double g = largest(u);
  if (!(g > 0) || !std::isfinite(g)) return; // at rest, or a NaN velocity: no sweep
  const double tau = sweep_reach / g;
  for (double& v : u) v *= tau;
  reach = largest(u);
  double far = 0;
  for (const double v : u) far = std::max(far, std::abs(v));
  // cell_search lists the images -1, 0, 1 only while a cell plus the reach is under a period.
  if (!(far < kFar) || !(cell + reach + 1e-6 < box.length)) {
    reach = 0;
    return;
  }
  sweep = std::move(u);
}

void WideList::select(const Particles& p, const Periodicity& b, double list_skin, int threads,
                      const std::vector<Extra>& extras, std::vector<std::uint32_t>& new_offsets,
                      std::vector<PairEntry>& new_entries) const {
  // cell_search's test, term for term: the image (sx, sy) of the pair's unwrapped image index
  // at the present image counters, the shift sx L (an int times a double, as there), the
  // cut-off (r_i + s) + r_j and the strict comparison of squares. Only images -1, 0, 1 are
  // listed (the cells' 3 x 3 columns); any other is more than a period away. A grain's
  // movers' pairs are merged in by entry_less (a pair in both is taken once).
  const auto partners_of = [&](std::size_t i, std::vector<PairEntry>& mine) {
    const std::uint32_t e0 = offsets[i], e1 = offsets[i + 1];
    const auto x0 = std::lower_bound(extras.begin(), extras.end(), std::uint32_t(i),
                                     [](const Extra& a, std::uint32_t o) { return a.owner < o; });
    auto x1 = x0;
    while (x1 != extras.end() && x1->owner == i) ++x1;
    const std::size_t most = (e1 - e0) + std::size_t(x1 - x0);
    if (mine.size() < most) mine.resize(most);
    PairEntry* const out = mine.data();
    const Vec3 xi = p.x[i];
    const double ri = p.r[i] + list_skin;
    const std::int32_t img_xi = p.img_x[i], img_yi = p.img_y[i];
    std::size_t count = 0;
    const auto test = [&](PairEntry en) {
      const std::uint32_t j = en.j;
      const int sx = en.kx + p.img_x[j] - img_xi, sy = en.ky + p.img_y[j] - img_yi;
      const bool near_image = unsigned(sx + 1) <= 2u && unsigned(sy + 1) <= 2u;
      const double shift_x = sx * b.length, shift_y = sy * b.width;
      const Vec3 xj{p.x[j].x + shift_x, p.x[j].y + shift_y, p.x[j].z};
      const double cut = ri + p.r[j];
      en.sx = std::int8_t(sx);
      en.sy = std::int8_t(sy);
      out[count] = en;
      count += near_image & (norm2(xi - xj) < cut * cut);
    };
    if (x0 == x1) {
      for (std::uint32_t e = e0; e < e1; ++e) test(entries[e]);
    } else {
      std::uint32_t e = e0;
      for (auto x = x0; x != x1; ++x) {
        while (e < e1 && entry_less(entries[e], x->entry)) test(entries[e++]);
        if (e < e1 && !entry_less(x->entry, entries[e])) ++e; // the same pair: once
        test(x->entry);
      }
      while (e < e1) test(entries[e++]);
    }
    return count;
  };
  collect_partners(p.size(), threads, entries.size() / 2, partners_of, new_offsets, new_entries);
}

} // namespace chute::dem
