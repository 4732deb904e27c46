#include "chute/dem/neighbour_list.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <omp.h>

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

double NeighbourList::cell_size(const Particles& p, double skin) noexcept {
  double rmax = 0.0;
  for (double r : p.r) rmax = std::max(rmax, r);
  return 2.0 * rmax + skin;
}

bool NeighbourList::needs_rebuild(const Particles& p, int threads) const noexcept {
  if (x_at_rebuild.size() != p.size()) return true;
  const long n = static_cast<long>(p.size());
  const double lim2 = 0.25 * skin * skin;
  // Verlet's criterion up to a common streamwise shift c: |d_i - d_j| <= |d_i - c| + |d_j - c|
  // for any c, so no pair can have closed in by more than the skin while every grain stays
  // within skin/2 of the shifted reference; walls are planes of constant y and z, computed for
  // every grain, and do not care. A fast chute moves as a sheared plug (D's per hundred steps
  // at V_L ~ 20) while grains barely move relative to each other: the midrange shift makes the
  // rebuild rate follow the shear, not the speed (LAMMPS's criterion follows the speed).
  const auto disp = [&](long i) { return p.x[i] - x_at_rebuild[i]; };
  if (within_shifted(n, disp, lim2, false, threads)) return false;
  // A sheared bed: the shift cell by cell (cells_within), from the same displacements the
  // drift's bounds gather (Simulation::step), so its surely-test implies this one.
  const double cell = cell_size(p, skin);
  std::array<double, kDriftCells> lo, hi;
  lo.fill(std::numeric_limits<double>::infinity());
  hi.fill(-std::numeric_limits<double>::infinity());
  double yz2 = 0.0;
  for (long i = 0; i < n; ++i) {
    const Vec3 d = disp(i);
    const int s = drift_cell(x_at_rebuild[i].y, x_at_rebuild[i].z, cell, drift_columns);
    lo[s] = std::min(lo[s], d.x), hi[s] = std::max(hi[s], d.x);
    yz2 = std::max(yz2, d.y * d.y + d.z * d.z);
  }
  return !cells_within(lo.data(), hi.data(), yz2, 0.5 * skin, 1.0, drift_columns);
}

bool NeighbourList::surely_within_skin(double lo, double hi, double yz2) const noexcept {
  return surely_within(lo, hi, yz2, 0.5 * skin); // needs_rebuild()'s shift and limit
}

void NeighbourList::carry_history(const std::vector<std::uint32_t>& new_offsets,
                                  const std::vector<PairEntry>& new_entries) {
  // In place, so a rebuild holds one history array, not two (at 1e6 grains, 100 B a grain).
  // Both lists are sorted by (grain, entry_less), so a surviving pair's old slot a and new
  // slot b grow together: a < a' gives b < b'. Moving the springs that go down (b < a) in
  // ascending order never overwrites a spring still to move (one at b would have to come from
  // below a and go above b, against the order), nor do those going up (b > a) in descending
  // order; then the new pairs' slots are cleared. A grown list grows its capacity by a
  // sixteenth at a time, so most rebuilds allocate nothing.
  const std::size_t n = new_offsets.size() - 1, m = new_entries.size();
  if (m > history.size()) {
    if (m > history.capacity()) history.reserve(m + m / 16);
    history.resize(m);
  }
  // The (old, new) slots of grain i's surviving pairs, ascending or descending.
  const auto pairs_of = [&](std::size_t i, bool ascending, auto&& f) {
    const std::uint32_t a0 = offsets[i], a1 = offsets[i + 1];
    const std::uint32_t b0 = new_offsets[i], b1 = new_offsets[i + 1];
    if (ascending) {
      for (std::uint32_t a = a0, b = b0; a < a1 && b < b1;) {
        if (entry_less(entries[a], new_entries[b]))
          ++a;
        else if (entry_less(new_entries[b], entries[a]))
          ++b;
        else
          f(a++, b++);
      }
    } else {
      for (std::uint32_t a = a1, b = b1; a > a0 && b > b0;) {
        if (entry_less(entries[a - 1], new_entries[b - 1]))
          --b;
        else if (entry_less(new_entries[b - 1], entries[a - 1]))
          --a;
        else
          f(--a, --b);
      }
    }
  };
  for (std::size_t i = 0; i < n; ++i)
    pairs_of(i, true, [&](std::uint32_t a, std::uint32_t b) {
      if (b < a) history[b] = history[a];
    });
  for (std::size_t i = n; i-- > 0;)
    pairs_of(i, false, [&](std::uint32_t a, std::uint32_t b) {
      if (b > a) history[b] = history[a];
    });
  // The new pairs: every slot of the new list that no surviving pair moved into.
  for (std::size_t i = 0; i < n; ++i) {
    std::uint32_t next = new_offsets[i];
    pairs_of(i, true, [&](std::uint32_t, std::uint32_t b) {
      while (next < b) history[next++] = Vec3{};
      ++next;
    });
    while (next < new_offsets[i + 1]) history[next++] = Vec3{};
  }
  history.resize(m);
}

void NeighbourList::rebuild(Particles& p, const Periodicity& box, double skin_, bool keep_history,
                            int threads) {
  threads = std::max(1, threads);
  skin = skin_;
  const std::size_t n = p.size();
  // Not read until it is set at the end: freed while the old and the new list are both held.
  std::vector<Vec3>().swap(x_at_rebuild);
  // Wrap into the periodic box; the image counters keep unwrapped positions recoverable.
#pragma omp parallel for num_threads(threads) schedule(static) if (threads > 1)
  for (std::size_t i = 0; i < n; ++i) {
    const double sx = std::floor(p.x[i].x / box.length);
    if (sx != 0.0) {
      p.x[i].x -= sx * box.length;
      if (p.x[i].x >= box.length) p.x[i].x -= box.length; // round-off at the seam
      if (p.x[i].x < 0.0) p.x[i].x = 0.0;
      p.img_x[i] += static_cast<std::int32_t>(sx);
    }
    if (box.periodic_y) {
      const double sy = std::floor(p.x[i].y / box.width);
      if (sy != 0.0) {
        p.x[i].y -= sy * box.width;
        if (p.x[i].y >= box.width) p.x[i].y -= box.width;
        if (p.x[i].y < 0.0) p.x[i].y = 0.0;
        p.img_y[i] += static_cast<std::int32_t>(sy);
      }
    }
  }
  const double cell = cell_size(p, skin);
  drift_columns = box.periodic_y
                      ? 1
                      : std::clamp(static_cast<int>(std::ceil(box.width / cell)), 1, kDriftColumns);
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

  // Each grain's entries depend on nothing but the grain: threads take contiguous ranges and
  // their parts are joined in order, so the list is the serial one.
  std::vector<std::uint32_t> new_offsets(n + 1, 0);
  // The partners j < i of grain i within the cut-off (a pair is listed by its higher grain:
  // the force loop then sends every reaction to a grain it has passed, running up through
  // memory), sorted by (j, kx, ky) for the history merge, in mine[0, returned count); sets
  // `overflow` when a transverse image index does not fit the entry. Every candidate is
  // written and the count advances only for a partner: half the candidates are j > i and a
  // fifth of the rest are out of reach, both unpredictable, and a branch on each cost more than
  // the stores.
  auto partners_of = [&](std::size_t i, std::vector<PairEntry>& mine, bool& overflow) {
    std::size_t count = 0;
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
    std::sort(mine.begin(), mine.begin() + std::ptrdiff_t(count), entry_less);
    return count;
  };
  std::vector<std::vector<PairEntry>> parts(threads);
  bool ky_overflow = false;
#pragma omp parallel num_threads(threads) if (threads > 1) reduction(|| : ky_overflow)
  {
    // Fewer threads than asked for (a thread limit): each takes every got-th part, so every
    // part is made whatever OpenMP gives.
    const int tid = threads > 1 ? omp_get_thread_num() : 0;
    const int got = threads > 1 ? omp_get_num_threads() : 1;
    std::vector<PairEntry> mine;
    for (int k = tid; k < threads; k += got) {
      const std::size_t i0 = n * k / threads, i1 = n * (k + 1) / threads;
      std::vector<PairEntry>& out = parts[k];
      out.reserve((entries.size() + n) / threads + 16);
      for (std::size_t i = i0; i < i1; ++i) {
        const std::size_t count = partners_of(i, mine, ky_overflow);
        new_offsets[i + 1] = static_cast<std::uint32_t>(count);
        out.insert(out.end(), mine.begin(), mine.begin() + std::ptrdiff_t(count));
      }
    }
  }
  if (ky_overflow) // two neighbours 32768 y periods apart in unwrapped coordinates
    throw std::runtime_error("neighbour list: transverse image index beyond +-32767 periods "
                             "(geometry.y_period too small for this run's length)");
  for (std::size_t i = 0; i < n; ++i) new_offsets[i + 1] += new_offsets[i];
  std::vector<PairEntry> new_entries;
  if (threads == 1) {
    new_entries = std::move(parts[0]); // no second copy of the list at the peak
  } else {
    new_entries.reserve(new_offsets[n]);
    for (auto& part : parts) {
      new_entries.insert(new_entries.end(), part.begin(), part.end());
      std::vector<PairEntry>().swap(part);
    }
  }

  if (keep_history) {
    if (offsets.size() == n + 1 && history.size() == entries.size())
      carry_history(new_offsets, new_entries);
    else { // the first list
      refit(history, new_entries.size());
      std::fill(history.begin(), history.end(), Vec3{});
    }
  } else {
    history.clear();
  }
  offsets = std::move(new_offsets);
  entries = std::move(new_entries);
  x_at_rebuild = p.x;
  ++rebuild_count;
}

} // namespace chute::dem
