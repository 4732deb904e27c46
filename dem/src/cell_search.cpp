#include "cell_search.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <stdexcept>

namespace chute::dem {
namespace {

// The cells are indexed by column (ix, iy), dense, with each column's grains sorted by their
// z cell: the channel is open at the top, so z is unbounded, and a dense z index could be as
// large as the highest grain's height. A grain's 27 neighbour cells are then 9 runs of grains,
// found by a short search within each column, where a search over all occupied cells (what the
// list did until session 12) took half of every rebuild.
struct CellGrid {
  int nx = 1, ny = 1;
  double cx = 1, cy = 1, cz = 1;
  bool periodic_y = false;
  std::size_t column(int ix, int iy) const noexcept { return std::size_t(iy) * nx + ix; }
};

/// z cells as 32-bit numbers, biased so unsigned order is signed order (the sort key's high word).
constexpr std::uint32_t kZBias = 0x80000000u;

} // namespace

void cell_search(const Particles& p, const Periodicity& box, double skin, int threads,
                 std::size_t expected, std::vector<std::uint32_t>& offsets,
                 std::vector<PairEntry>& entries) {
  const std::size_t n = p.size();
  const double cell = NeighbourList::cell_size(p, skin);
  CellGrid g;
  g.periodic_y = box.periodic_y;
  g.nx = std::max(1, static_cast<int>(std::floor(box.length / cell)));
  g.ny = std::max(1, static_cast<int>(std::floor(box.width / cell)));
  // At most about four columns a grain (a few grains in a wide box): wider columns, halved in
  // number along their longer side, are as correct (any cell at least the cut-off is) and keep
  // the index's memory bounded by the grains, not by the channel's area.
  const double max_columns = 4.0 * double(n) + 4096.0;
  while (double(g.nx) * double(g.ny) > max_columns) {
    int& more = g.nx >= g.ny ? g.nx : g.ny;
    more = std::max(3, more / 2);
  }
  g.cx = box.length / g.nx;
  g.cy = box.width / g.ny;
  g.cz = cell;

  auto cell_of = [&](const Vec3& x, int& ix, int& iy, std::int32_t& iz) {
    ix = std::clamp(static_cast<int>(x.x / g.cx), 0, g.nx - 1);
    iy = std::clamp(static_cast<int>(std::floor(x.y / g.cy)), 0, g.ny - 1);
    // Far below or above (or NaN, which the tripwire reports): the end cells, which only
    // gather more candidates for the exact distance test.
    const double fz = std::floor(x.z / g.cz);
    iz = !(fz > -2e9) ? -2000000000 : fz < 2e9 ? static_cast<std::int32_t>(fz) : 2000000000;
  };
  // The grains by column (a counting sort), then each column by (z cell, number). Each grain's
  // cell is found twice rather than held, so the temporaries stay at 12 bytes a grain while the
  // old list is still held. Column c's grains are by_cell[column_start[c], column_start[c + 1]).
  const std::size_t columns = std::size_t(g.nx) * std::size_t(g.ny);
  std::vector<std::uint32_t> column_start(columns + 1, 0);
  std::vector<std::uint32_t> by_cell(n);
  std::vector<std::int32_t> cell_z(n); // the z cell of by_cell[a]
  {
    std::vector<std::uint32_t> column_of(n);
#pragma omp parallel for num_threads(threads) schedule(static) if (threads > 1)
    for (std::size_t i = 0; i < n; ++i) {
      int ix, iy;
      std::int32_t iz;
      cell_of(p.x[i], ix, iy, iz);
      column_of[i] = static_cast<std::uint32_t>(g.column(ix, iy));
    }
    for (std::size_t i = 0; i < n; ++i) ++column_start[column_of[i] + 1];
    for (std::size_t c = 0; c < columns; ++c) column_start[c + 1] += column_start[c];
    std::vector<std::uint32_t> next(column_start.begin(), column_start.end() - 1);
    for (std::size_t i = 0; i < n; ++i)
      by_cell[next[column_of[i]]++] = static_cast<std::uint32_t>(i);
  }
  {
    std::vector<std::uint64_t> keyed; // (z cell + bias) << 32 | grain, one column at a time
    for (std::size_t c = 0; c < columns; ++c) {
      const std::uint32_t a0 = column_start[c], a1 = column_start[c + 1];
      keyed.clear();
      for (std::uint32_t a = a0; a < a1; ++a) {
        int ix, iy;
        std::int32_t iz;
        cell_of(p.x[by_cell[a]], ix, iy, iz);
        keyed.push_back(std::uint64_t(std::uint32_t(iz) ^ kZBias) << 32 | by_cell[a]);
      }
      std::sort(keyed.begin(), keyed.end());
      for (std::uint32_t a = a0; a < a1; ++a) {
        by_cell[a] = static_cast<std::uint32_t>(keyed[a - a0]);
        cell_z[a] = static_cast<std::int32_t>(std::uint32_t(keyed[a - a0] >> 32) ^ kZBias);
      }
    }
  }

  // The partners j < i of grain i within the cut-off (a pair is listed by its higher grain:
  // the force loop then sends every reaction to a grain it has passed, running up through
  // memory), sorted by (j, kx, ky) for the history merge. Every candidate is written and the
  // count advances only for a partner: half the candidates are j > i and a fifth of the rest
  // are out of reach, both unpredictable, and a branch on each cost more than the stores.
  std::atomic<bool> ky_overflow{false};
  auto partners_of = [&](std::size_t i, std::vector<PairEntry>& mine) {
    std::size_t count = 0;
    bool overflow = false;
    int ix, iy;
    std::int32_t iz;
    cell_of(p.x[i], ix, iy, iz);
    const Vec3 xi = p.x[i];
    const double ri = p.r[i] + skin;
    const std::int32_t img_xi = p.img_x[i], img_yi = p.img_y[i];
    const std::int32_t* const zs = cell_z.data();
    for (int dy = -1; dy <= 1; ++dy) {
      int jy = iy + dy, sy = 0;
      if (jy < 0 || jy >= g.ny) {
        if (!g.periodic_y) continue;
        sy = jy < 0 ? -1 : 1;
        jy -= sy * g.ny;
      }
      for (int dx = -1; dx <= 1; ++dx) {
        int jx = ix + dx, sx = 0;
        if (jx < 0 || jx >= g.nx) {
          sx = jx < 0 ? -1 : 1;
          jx -= sx * g.nx;
        }
        // The column's grains in the z cells iz - 1 .. iz + 1: one run of by_cell.
        const std::size_t c = g.column(jx, jy);
        const std::int32_t* const col = zs + column_start[c];
        const std::int32_t* const col_end = zs + column_start[c + 1];
        const std::size_t a0 = std::size_t(std::lower_bound(col, col_end, iz - 1) - zs);
        const std::size_t a1 = std::size_t(std::lower_bound(zs + a0, col_end, iz + 2) - zs);
        if (mine.size() < count + (a1 - a0)) mine.resize(count + (a1 - a0));
        PairEntry* const out = mine.data();
        const double shift_x = sx * box.length, shift_y = sy * box.width;
        for (std::size_t a = a0; a < a1; ++a) {
          const std::uint32_t j = by_cell[a];
          const Vec3 xj{p.x[j].x + shift_x, p.x[j].y + shift_y, p.x[j].z};
          const double cut = ri + p.r[j];
          PairEntry& e = out[count];
          e.j = j;
          e.sx = std::int8_t(sx);
          e.sy = std::int8_t(sy);
          e.kx = sx - p.img_x[j] + img_xi;
          const int ky = sy - p.img_y[j] + img_yi;
          e.ky = static_cast<std::int16_t>(ky);
          const bool partner = (j < i) & (norm2(xi - xj) < cut * cut);
          overflow |= partner & (ky != static_cast<std::int16_t>(ky));
          count += partner;
        }
      }
    }
    if (overflow) ky_overflow.store(true, std::memory_order_relaxed);
    std::sort(mine.begin(), mine.begin() + std::ptrdiff_t(count), entry_less);
    return count;
  };
  collect_partners(n, threads, expected, partners_of, offsets, entries);
  if (ky_overflow.load()) // two neighbours 32768 y periods apart in unwrapped coordinates
    throw std::runtime_error("neighbour list: transverse image index beyond +-32767 periods "
                             "(geometry.y_period too small for this run's length)");
}

} // namespace chute::dem
