#pragma once
// Cell lists + Verlet lists with a skin, periodic in x (and in y when the scene says so), with
// z unbounded: the cells are indexed by column (x, y), at most about four columns a grain, and
// each column's grains are sorted by z cell, so memory scales with the number of grains, never
// with the channel's area or the height of the highest grain.
//
// Each pair appears once (j < i: the higher grain lists it), with the periodic image of j it
// interacts through. Contact history lives here, next to the list entries, keyed by (j, k)
// where k = s - img_j + img_i is the image index in unwrapped coordinates: it does not change
// when a grain is wrapped across the seam, so a sliding contact keeps its spring across the
// seam and across rebuilds.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "chute/dem/pair_entry.hpp"
#include "chute/dem/particles.hpp"
#include "chute/dem/wide_list.hpp"

namespace chute::dem {

/// Verlet's criterion up to a common streamwise shift c (NeighbourList::needs_rebuild): true when
/// every displacement disp(i), i < n, is within sqrt(lim2) of c e_x, c the midrange of their x.
/// A NaN displacement counts as within unless `nan_moves`. min, max and "any" are exact in any
/// order: the answer does not depend on the threads.
template <class Disp>
bool within_shifted(long n, const Disp& disp, double lim2, bool nan_moves, int threads) noexcept {
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
#pragma omp parallel for num_threads(threads) schedule(static) reduction(min                       \
                                                                         : lo)                     \
    reduction(max                                                                                  \
              : hi) if (threads > 1)
  for (long i = 0; i < n; ++i) {
    const double dx = disp(i).x;
    lo = std::min(lo, dx);
    hi = std::max(hi, dx);
  }
  const double c = n ? 0.5 * (lo + hi) : 0.0;
  int moved = 0;
#pragma omp parallel for num_threads(threads) schedule(static) reduction(| : moved) if (threads > 1)
  for (long i = 0; i < n; ++i) {
    Vec3 d = disp(i);
    d.x -= c;
    const double d2 = norm2(d);
    moved |= nan_moves ? !(d2 <= lim2) : d2 > lim2;
  }
  return moved == 0;
}

/// The sufficient test of within_shifted() from bounds gathered during the drift: streamwise
/// displacements in [lo, hi] and transverse squares <= yz2 leave every grain within `lim` of
/// the midrange shift, since |d_x - c| <= (hi - lo)/2 for c = (lo + hi)/2. The margin 1e-9
/// covers the rounding of both computations (relative 1e-16 each), so "surely" holds in
/// floating point too.
inline bool surely_within(double lo, double hi, double yz2, double lim) noexcept {
  const double half = 0.5 * (hi - lo);
  return half * half + yz2 <= (1.0 - 1e-9) * lim * lim;
}

/// Cells of the channel's cross-section for the rebuild criterion (NeighbourList::needs_rebuild):
/// the grains' (y, z) at the rebuild in squares one list cell (2 r_max + skin) wide, the top row
/// taking every grain above. In a confined chute the base and the surface, the side walls and
/// the centre move apart by far more than the skin while neighbours barely move relative to
/// each other. Periodic in y, or before a list records its columns, one column spans the width.
inline constexpr int kDriftRows = 32, kDriftColumns = 64, kDriftCells = kDriftRows * kDriftColumns;
inline int drift_cell(double y0, double z0, double cell, int columns) noexcept {
  const auto clamp = [](double v, int n) {
    const double s = std::floor(v);
    return !(s > 0.0) ? 0 : s >= n - 1 ? n - 1 : static_cast<int>(s); // NaN: 0
  };
  return (columns > 1 ? clamp(y0 / cell, columns) : 0) * kDriftRows + clamp(z0 / cell, kDriftRows);
}

/// Verlet's criterion cell by cell. A pair that was not listed was more than r_i + r_j + skin
/// apart at the rebuild; to touch now its grains must have closed in by more than the skin.
/// While every grain has moved less than skin/2 across the channel (yz2 <= lim^2), grains whose
/// y or z at the rebuild were a cell apart or more cannot touch, and grains closer than a cell
/// in both lie in the same or neighbouring cells (sides and corners). For each such pair of
/// cells the midrange shift c of their streamwise ranges [lo, hi] gives |d_i - c| <= lim for both
/// grains (as in surely_within), so |d_i - d_j| <= skin for every pair that could touch.
/// `margin` < 1 makes the test sufficient in floating point (surely_within's 1 - 1e-9). True:
/// the list holds.
inline bool cells_within(const double* lo, const double* hi, double yz2, double lim, double margin,
                         int columns) noexcept {
  const double lim2 = margin * lim * lim;
  if (!(yz2 <= lim2)) return false;
  const auto holds = [&](int a, int b) {
    const double l = std::min(lo[a], lo[b]), h = std::max(hi[a], hi[b]);
    if (l > h) return true; // both empty
    const double half = 0.5 * (h - l);
    return half * half + yz2 <= lim2;
  };
  for (int iy = 0; iy < columns; ++iy)
    for (int iz = 0; iz < kDriftRows; ++iz) {
      const int c = iy * kDriftRows + iz;
      if (!holds(c, c)) return false;
      if (iz + 1 < kDriftRows && !holds(c, c + 1)) return false;
      if (iy + 1 < columns) {
        const int r = c + kDriftRows; // the next column: below, beside, above
        if (!holds(c, r) || (iz > 0 && !holds(c, r - 1)) ||
            (iz + 1 < kDriftRows && !holds(c, r + 1)))
          return false;
      }
    }
  return true;
}

/// v with exactly `size` elements (their values to be set), never the old and the new array at
/// once: a vector grown by resize() doubles its capacity, and assign() allocates the new array
/// before freeing the old. For the arrays that scale with the list, which the next lists
/// change by a few %: room for a sixteenth more.
template <class T>
void refit(std::vector<T>& v, std::size_t size) {
  if (size > v.capacity() || size < v.capacity() / 2) std::vector<T>().swap(v);
  if (size > v.capacity()) v.reserve(size + size / 16);
  v.resize(size);
}

class NeighbourList {
public:
  /// Wraps positions into the periodic box (updating image counters), rebuilds the list with
  /// cut-off r_i + r_j + skin, and carries the tangential history of surviving pairs over.
  /// The list is the same, entry for entry, whatever the number of threads.
  void rebuild(Particles& p, const Periodicity& box, double skin, bool keep_history,
               int threads = 1);
  /// True when the list may miss a pair that touches: some grain moved more than skin/2 from a
  /// common streamwise shift of all grains, and the cell-by-cell test (cells_within) fails too.
  bool needs_rebuild(const Particles& p, int threads = 1) const noexcept;
  /// True when displacements since the last rebuild with streamwise components in [lo, hi] and
  /// transverse squares d_y^2 + d_z^2 <= yz2 cannot make needs_rebuild() true: a sufficient
  /// test from bounds gathered during the drift. When it fails, needs_rebuild() decides, so the
  /// rebuild steps are exactly those of needs_rebuild() alone.
  bool surely_within_skin(double lo, double hi, double yz2) const noexcept;

  /// The side of the list's cells: the largest cut-off, 2 r_max + skin.
  static double cell_size(const Particles& p, double skin) noexcept;

  std::vector<std::uint32_t> offsets; ///< entries of grain i: [offsets[i], offsets[i+1])
  std::vector<PairEntry> entries;
  std::vector<Vec3> history; ///< tangential spring per entry (empty when frictionless)
  std::vector<Vec3> x_at_rebuild;
  double skin = 0.2;
  /// Columns across the width of the rebuild criterion's cells (drift_cell): set at each
  /// rebuild from the box, 1 when periodic in y. Saved with a checkpoint (a resume decides its
  /// rebuilds as the run would have).
  int drift_columns = 1;
  std::uint64_t rebuild_count = 0;
  /// S - s of the wide list the rebuilds select from (wide_list.hpp); 0: each rebuild searches
  /// the cells. The list is the same either way: this decides only the cost.
  double wide_margin = kWideMargin;
  static constexpr double kWideMargin = 0.4;
  WideList wide;

private:
  /// history for the new list, moved in place from the old one (entries, offsets: still old).
  void carry_history(const std::vector<std::uint32_t>& new_offsets,
                     const std::vector<PairEntry>& new_entries);
};

} // namespace chute::dem
