#include "cell_search.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <type_traits>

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

/// z as a 32-bit number whose unsigned order is the order of z rounded to float (the sort key's
/// high word); NaN (which the tripwire reports) as -inf.
std::uint32_t z_key(double z) noexcept {
  const float f = z == z ? static_cast<float>(z) : -std::numeric_limits<float>::infinity();
  std::uint32_t u;
  std::memcpy(&u, &f, sizeof u);
  return u & 0x80000000u ? ~u : u | 0x80000000u;
}

/// The grains p.x (wrapped into the box) in columns at least `cell` wide: by column (a counting
/// sort), then each column by (z, number). Column c's grains are
/// by_cell[column_start[c], column_start[c + 1]). A grain's candidates are those of the 3 x 3
/// columns around it within `cell` in z: one run of each column, two cells high, where z
/// cells would give three.
struct CellIndex {
  CellGrid g;
  std::vector<std::uint32_t> column_start, by_cell;
  std::vector<std::uint32_t> key_z; // z_key of by_cell[a]

  CellIndex(const Particles& p, const Periodicity& box, double cell, int threads) {
    const std::size_t n = p.size();
    g.periodic_y = box.periodic_y;
    g.nx = std::max(1, static_cast<int>(std::floor(box.length / cell)));
    g.ny = std::max(1, static_cast<int>(std::floor(box.width / cell)));
    // At most about four columns a grain (a few grains in a wide box): wider columns, halved in
    // number along their longer side, are as correct (any cell at least the cut-off is) and
    // keep the index's memory bounded by the grains, not by the channel's area.
    const double max_columns = 4.0 * double(n) + 4096.0;
    while (double(g.nx) * double(g.ny) > max_columns) {
      int& more = g.nx >= g.ny ? g.nx : g.ny;
      more = std::max(3, more / 2);
    }
    g.cx = box.length / g.nx;
    g.cy = box.width / g.ny;
    g.cz = cell;
    // Each grain's cell is found twice rather than held, so the temporaries stay at 12 bytes a
    // grain while the old list is still held.
    const std::size_t columns = std::size_t(g.nx) * std::size_t(g.ny);
    column_start.assign(columns + 1, 0);
    by_cell.resize(n);
    key_z.resize(n);
    {
      std::vector<std::uint32_t> column_of(n);
#pragma omp parallel for num_threads(threads) schedule(static) if (threads > 1)
      for (std::size_t i = 0; i < n; ++i) {
        int ix, iy;
        cell_of(p.x[i], ix, iy);
        column_of[i] = static_cast<std::uint32_t>(g.column(ix, iy));
      }
      for (std::size_t i = 0; i < n; ++i) ++column_start[column_of[i] + 1];
      for (std::size_t c = 0; c < columns; ++c) column_start[c + 1] += column_start[c];
      std::vector<std::uint32_t> next(column_start.begin(), column_start.end() - 1);
      for (std::size_t i = 0; i < n; ++i)
        by_cell[next[column_of[i]]++] = static_cast<std::uint32_t>(i);
    }
    std::vector<std::uint64_t> keyed; // z_key << 32 | grain, one column at a time
    for (std::size_t c = 0; c < columns; ++c) {
      const std::uint32_t a0 = column_start[c], a1 = column_start[c + 1];
      keyed.clear();
      for (std::uint32_t a = a0; a < a1; ++a)
        keyed.push_back(std::uint64_t(z_key(p.x[by_cell[a]].z)) << 32 | by_cell[a]);
      std::sort(keyed.begin(), keyed.end());
      for (std::uint32_t a = a0; a < a1; ++a) {
        by_cell[a] = static_cast<std::uint32_t>(keyed[a - a0]);
        key_z[a] = static_cast<std::uint32_t>(keyed[a - a0] >> 32);
      }
    }
  }

  void cell_of(const Vec3& x, int& ix, int& iy) const noexcept {
    ix = std::clamp(static_cast<int>(x.x / g.cx), 0, g.nx - 1);
    iy = std::clamp(static_cast<int>(std::floor(x.y / g.cy)), 0, g.ny - 1);
  }

  /// The z keys a grain at z looks within: [lo, hi] holds every z_key of z +- cz. 1e-6 covers
  /// the rounding of z -+ cz in double; rounding to float keeps the order.
  void z_range(double z, std::uint32_t& lo, std::uint32_t& hi) const noexcept {
    lo = z_key(z - g.cz - 1e-6);
    hi = z_key(z + g.cz + 1e-6);
  }
  /// Column c's grains with z keys in [lo, hi]: by_cell[a0, a1).
  void run(std::size_t c, std::uint32_t lo, std::uint32_t hi, std::size_t& a0,
           std::size_t& a1) const noexcept {
    const std::uint32_t* const zs = key_z.data();
    const std::uint32_t* const col = zs + column_start[c];
    const std::uint32_t* const col_end = zs + column_start[c + 1];
    a0 = std::size_t(std::lower_bound(col, col_end, lo) - zs);
    a1 = std::size_t(std::upper_bound(zs + a0, col_end, hi) - zs);
  }
};

} // namespace

void cell_search(const Particles& p, const Periodicity& box, double skin, int threads,
                 std::size_t expected, std::vector<std::uint32_t>& offsets,
                 std::vector<PairEntry>& entries, const Sweep& sweep) {
  const std::size_t n = p.size();
  const double cell = NeighbourList::cell_size(p, skin);
  const CellIndex index(p, box, cell, threads);
  const CellGrid& g = index.g;
  const std::vector<std::uint32_t>& by_cell = index.by_cell;

  // The partners j < i of grain i within the cut-off (a pair is listed by its higher grain:
  // the force loop then sends every reaction to a grain it has passed, running up through
  // memory), sorted by (j, kx, ky) for the history merge. Every candidate is written and the
  // count advances only for a partner: half the candidates are j > i and a fifth of the rest
  // are out of reach, both unpredictable, and a branch on each cost more than the stores.
  std::atomic<bool> ky_overflow{false};
  // A sweep's candidates: the columns that x_i -+ (a cell + reach) fall in, which the raw
  // column index reaches from -nx to 2 nx - 1 (images -1, 0, 1) while that is under a period.
  // 1e-6 covers the rounding of x / cx at the columns' edges.
  const double x_pad = sweep.dx ? cell + sweep.reach + 1e-6 : 0.0;
  if (sweep.dx && !(sweep.reach >= 0 && x_pad < box.length))
    throw std::logic_error("cell_search: a sweep's reach must be under a period less a cell");
  auto partners_of = [&](std::size_t i, std::vector<PairEntry>& mine) {
    std::size_t count = 0;
    bool overflow = false;
    int ix, iy;
    std::uint32_t z_lo, z_hi;
    index.cell_of(p.x[i], ix, iy);
    index.z_range(p.x[i].z, z_lo, z_hi);
    const Vec3 xi = p.x[i];
    const double ri = p.r[i] + skin;
    const std::int32_t img_xi = p.img_x[i], img_yi = p.img_y[i];
    const double sweep_i = sweep.dx ? sweep.dx[i] : 0.0;
    // The column (raw index jx_raw, image sx applied) at row jy, image sy.
    const auto column = [&](int jx_raw, int jy, int sy, auto swept) {
      const int sx = jx_raw < 0 ? -1 : jx_raw >= g.nx ? 1 : 0;
      const int jx = jx_raw - sx * g.nx;
      std::size_t a0, a1;
      index.run(g.column(jx, jy), z_lo, z_hi, a0, a1);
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
        Vec3 d = xi - xj;
        if constexpr (decltype(swept)::value) {
          // The segment's closest point to 0 in x: none of it when it crosses 0.
          const double end = d.x + (sweep_i - sweep.dx[j]);
          d.x = (d.x > 0) == (end > 0) ? std::min(std::abs(d.x), std::abs(end)) : 0.0;
        }
        const bool partner = (j < i) & (norm2(d) < cut * cut);
        overflow |= partner & (ky != static_cast<std::int16_t>(ky));
        count += partner;
      }
    };
    for (int dy = -1; dy <= 1; ++dy) {
      int jy = iy + dy, sy = 0;
      if (jy < 0 || jy >= g.ny) {
        if (!g.periodic_y) continue;
        sy = jy < 0 ? -1 : 1;
        jy -= sy * g.ny;
      }
      if (!sweep.dx) {
        for (int dx = -1; dx <= 1; ++dx) column(ix + dx, jy, sy, std::false_type{});
      } else {
        const int lo = static_cast<int>(std::floor((xi.x - x_pad) / g.cx));
        const int hi = static_cast<int>(std::floor((xi.x + x_pad) / g.cx));
        for (int jx = std::max(lo, -g.nx); jx <= std::min(hi, 2 * g.nx - 1); ++jx)
          column(jx, jy, sy, std::true_type{});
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

bool mover_search(const Particles& p, const Periodicity& box, double skin, int threads,
                  const std::vector<std::uint32_t>& movers, std::vector<WideList::Extra>& extras) {
  extras.clear();
  if (movers.empty()) return true;
  const CellIndex index(p, box, NeighbourList::cell_size(p, skin), threads);
  const CellGrid& g = index.g;
  bool overflow = false;
  for (const std::uint32_t m : movers) {
    int ix, iy;
    std::uint32_t z_lo, z_hi;
    index.cell_of(p.x[m], ix, iy);
    index.z_range(p.x[m].z, z_lo, z_hi);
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
        std::size_t a0, a1;
        index.run(g.column(jx, jy), z_lo, z_hi, a0, a1);
        const double shift_x = sx * box.length, shift_y = sy * box.width;
        for (std::size_t a = a0; a < a1; ++a) {
          const std::uint32_t k = index.by_cell[a];
          if (k == m) continue;
          const Vec3 xk{p.x[k].x + shift_x, p.x[k].y + shift_y, p.x[k].z};
          const double cut = p.r[m] + p.r[k] + skin + 1e-9;
          if (!(norm2(p.x[m] - xk) < cut * cut)) continue;
          // m sees k through (sx, sy); the higher grain sees the lower through its own shifts.
          const bool m_lists = m > k;
          const std::uint32_t i = m_lists ? m : k, j = m_lists ? k : m;
          const int ex = m_lists ? sx : -sx, ey = m_lists ? sy : -sy;
          const int ky = ey - p.img_y[j] + p.img_y[i];
          overflow |= ky != static_cast<std::int16_t>(ky);
          PairEntry e;
          e.j = j;
          e.kx = ex - p.img_x[j] + p.img_x[i];
          e.ky = static_cast<std::int16_t>(ky);
          e.sx = std::int8_t(ex);
          e.sy = std::int8_t(ey);
          extras.push_back({i, e});
        }
      }
    }
  }
  // Two movers find their pair twice.
  const auto less = [](const WideList::Extra& a, const WideList::Extra& c) {
    return a.owner != c.owner ? a.owner < c.owner : entry_less(a.entry, c.entry);
  };
  std::sort(extras.begin(), extras.end(), less);
  extras.erase(std::unique(extras.begin(), extras.end(),
                           [&](const WideList::Extra& a, const WideList::Extra& c) {
                             return !less(a, c) && !less(c, a);
                           }),
               extras.end());
  return !overflow;
}

} // namespace chute::dem
