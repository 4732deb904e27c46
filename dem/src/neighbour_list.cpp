#include "chute/dem/neighbour_list.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <omp.h>

#include "cell_search.hpp"

namespace chute::dem {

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
  std::vector<std::uint32_t> new_offsets;
  std::vector<PairEntry> new_entries;
  if (wide_margin > 0) { // selected from the wide list, made anew when it no longer holds
    std::vector<std::uint32_t> movers;
    std::vector<WideList::Extra> extras;
    if (!wide.usable(p, box, skin, threads, movers) ||
        !wide.mover_pairs(p, box, skin, threads, movers, extras)) {
      wide.build(p, box, skin + wide_margin, threads, entries.size() * 2);
      extras.clear();
    }
    wide.select(p, box, skin, threads, extras, new_offsets, new_entries);
  } else {
    wide.clear();
    cell_search(p, box, skin, threads, entries.size(), new_offsets, new_entries);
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
