#include "chute/dem/neighbour_list.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <omp.h>

namespace chute::dem {
namespace {

// Cell keys pack (iz, iy, ix); iz is offset so slightly negative z (a grain pressed into the
// base between steps) still hashes, and is unbounded upwards in practice (2^40 cells).
constexpr std::int64_t kZOffset = 1 << 20;

struct CellGrid {
  int nx = 1, ny = 1;
  double cx = 1, cy = 1, cz = 1;
  bool periodic_y = false;
  std::int64_t key(int ix, int iy, std::int64_t iz) const noexcept {
    return ((iz + kZOffset) * ny + iy) * nx + ix;
  }
};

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
  return !within_shifted(n, disp, lim2, false, threads);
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
  CellGrid g;
  g.periodic_y = box.periodic_y;
  g.nx = std::max(1, static_cast<int>(std::floor(box.length / cell)));
  g.cx = box.length / g.nx;
  g.ny = std::max(1, static_cast<int>(std::floor(box.width / cell)));
  g.cy = box.width / g.ny;
  g.cz = cell;

  auto cell_of = [&](const Vec3& x, int& ix, int& iy, std::int64_t& iz) {
    ix = std::clamp(static_cast<int>(x.x / g.cx), 0, g.nx - 1);
    iy = std::clamp(static_cast<int>(std::floor(x.y / g.cy)), 0, g.ny - 1);
    iz = static_cast<std::int64_t>(std::floor(x.z / g.cz));
    iz = std::clamp<std::int64_t>(iz, -kZOffset + 1, (std::int64_t(1) << 40));
  };
  // The grains sorted by cell; the keyed pairs are dropped before the new list is made, which
  // is the rebuild's peak of memory (the old list and the new one are both held then).
  std::vector<std::uint32_t> by_cell(n);
  std::vector<std::int64_t> cell_keys;
  std::vector<std::uint32_t> cell_start; // occupied cells: their keys and ranges in by_cell
  {
    std::vector<std::pair<std::int64_t, std::uint32_t>> keyed(n);
#pragma omp parallel for num_threads(threads) schedule(static) if (threads > 1)
    for (std::size_t i = 0; i < n; ++i) {
      int ix, iy;
      std::int64_t iz;
      cell_of(p.x[i], ix, iy, iz);
      keyed[i] = {g.key(ix, iy, iz), static_cast<std::uint32_t>(i)};
    }
    std::sort(keyed.begin(), keyed.end());
    for (std::size_t a = 0; a < n; ++a) {
      by_cell[a] = keyed[a].second;
      if (a == 0 || keyed[a].first != keyed[a - 1].first) {
        cell_keys.push_back(keyed[a].first);
        cell_start.push_back(static_cast<std::uint32_t>(a));
      }
    }
    cell_start.push_back(static_cast<std::uint32_t>(n));
  }

  // Each grain's entries depend on nothing but the grain: threads take contiguous ranges and
  // their parts are joined in order, so the list is the serial one.
  std::vector<std::uint32_t> new_offsets(n + 1, 0);
  // The partners j < i of grain i within the cut-off (a pair is listed by its higher grain:
  // the force loop then sends every reaction to a grain it has passed, running up through
  // memory), sorted by (j, kx, ky) for the history
  // merge; sets `overflow` when a transverse image index does not fit the entry.
  auto partners_of = [&](std::size_t i, std::vector<PairEntry>& mine, bool& overflow) {
    mine.clear();
    int ix, iy;
    std::int64_t iz;
    cell_of(p.x[i], ix, iy, iz);
    for (int dz = -1; dz <= 1; ++dz)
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
          const std::int64_t key = g.key(jx, jy, iz + dz);
          const auto it = std::lower_bound(cell_keys.begin(), cell_keys.end(), key);
          if (it == cell_keys.end() || *it != key) continue;
          const std::size_t c = static_cast<std::size_t>(it - cell_keys.begin());
          for (std::uint32_t a = cell_start[c]; a < cell_start[c + 1]; ++a) {
            const std::uint32_t j = by_cell[a];
            if (j >= i) continue;
            const Vec3 xj{p.x[j].x + sx * box.length, p.x[j].y + sy * box.width, p.x[j].z};
            const double cut = p.r[i] + p.r[j] + skin;
            if (norm2(p.x[i] - xj) >= cut * cut) continue;
            PairEntry e;
            e.j = j;
            e.sx = sx;
            e.sy = sy;
            e.kx = sx - p.img_x[j] + p.img_x[i];
            const int ky = sy - p.img_y[j] + p.img_y[i];
            if (ky != static_cast<std::int16_t>(ky)) overflow = true;
            e.ky = static_cast<std::int16_t>(ky);
            mine.push_back(e);
          }
        }
      }
    std::sort(mine.begin(), mine.end(), entry_less);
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
        partners_of(i, mine, ky_overflow);
        new_offsets[i + 1] = static_cast<std::uint32_t>(mine.size());
        out.insert(out.end(), mine.begin(), mine.end());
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
