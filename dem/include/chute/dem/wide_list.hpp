#pragma once
// The wide list: the pairs within r_i + r_j + S (S, the wide skin, larger than the list's skin
// s), from which NeighbourList::rebuild selects its list by the exact distance test, instead of
// searching the cells at every rebuild.
//
// Why it is the list a cell search would make, entry for entry: a pair within r_i + r_j + s now
// was within r_i + r_j + s + |d_i - d_j| when the wide list was made (d: the displacements since,
// unwrapped), so it is in the wide list while |d_i - d_j| < S - s for every pair that can be that
// close (usable(): up to a streamwise shift per cell, as the Verlet criterion). The few grains
// that moved farther (a fast grain of the dilute top; up to a quarter of the grains) have their
// pairs found by a cell search for them alone (mover_pairs()), instead of the whole list being
// made anew for them. The
// selection runs the cell search's test on the same numbers (the image from the unwrapped image
// index, the same shift, cut-off and comparison), and keeps the wide list's order, which is the
// list's (entry_less, a unique key per grain). So the trajectories do not depend on S (nor on
// whether there is a wide list: NeighbourList::wide_margin = 0). In a flowing bed the shear
// trips the list's criterion every ten or so steps; the wide list lasts a few of those, and a
// selection reads the wide list's few entries a grain where the cell search sorts the grains
// into cells and tests all 27 cells' grains.
//
// The sheared frame: what ends a wide list in a sheared flow is the mean streamwise displacement
// of each height relative to its neighbours'. So the build sweeps it: each cell a of the
// criterion (drift_cell) gets the streamwise displacement sweep_a = tau u_a, u_a its grains' mean
// v_x at the build, tau such that neighbouring cells differ by at most kSweepReach, and the
// pairs listed are those within r_i + r_j + S at some point while every grain moves by
// lambda sweep_a e_x, lambda in [0, 1] (cell_search's Sweep). A pair within r_i + r_j + s now
// was within r_i + r_j + S of that segment when each grain stayed within lim_a of its cell's
// mean shift c_a and, for neighbouring cells, c_a - c_b lies within eps_ab of the segment from 0
// to sweep_a - sweep_b, with lim_a + lim_b + eps_ab <= S - s (usable()). The shear then ends the
// wide list only once the heights have moved past the sweep.
#include <cstdint>
#include <vector>

#include "chute/dem/pair_entry.hpp"
#include "chute/dem/particles.hpp"
#include "chute/dem/vec3.hpp"

namespace chute::dem {

struct WideList {
  std::vector<std::uint32_t> offsets; ///< entries of grain i: [offsets[i], offsets[i+1])
  std::vector<PairEntry> entries;     ///< (j, kx, ky) are the key; sx, sy as at the build
  std::vector<Vec3> x0;               ///< positions at the build (wrapped)
  std::vector<std::int32_t> img_x0, img_y0;
  double skin = 0; ///< S
  /// Per cell of usable(), the streamwise displacement the build swept (see the file's comment);
  /// empty: none (a bed at rest, or too short a period).
  std::vector<double> sweep;
  double cell = 0;          ///< the cells of usable(): 2 r_max + S
  int columns = 1;          ///< usable()'s columns across the width (1: periodic in y)
  Periodicity box;          ///< the box it was made in
  std::uint64_t grains = 0; ///< a digest of the grains' radii and ids at the build
  std::uint64_t build_count = 0;

  /// A pair found for a grain that moved too far (a mover): its owner (the higher grain) and
  /// its entry.
  struct Extra {
    std::uint32_t owner;
    PairEntry entry;
  };
  /// Whether the list can be selected from for the grains `p` and the list's skin s (see the
  /// file's comment): made for these grains, this box and a larger skin, with finite positions
  /// near the box. `movers` gets the grains, ascending, whose displacement since the build is
  /// more than `lim` from the streamwise shift c_a of their cell (its mean), where
  /// 2 lim + max |c_a - c_b| over neighbouring cells = S - s: every pair of other grains that is
  /// within r_i + r_j + s now is in the wide list. False when there are too many movers
  /// (kMaxMovers, kMoverShare).
  bool usable(const Particles& p, const Periodicity& box, double list_skin, int threads,
              std::vector<std::uint32_t>& movers) const;
  /// Made anew (cell_search) for the positions p.x, wrapped into the box, with skin S.
  void build(const Particles& p, const Periodicity& box, double wide_skin, int threads,
             std::size_t expected);
  /// The pairs of the movers within r_i + r_j + list_skin now (and a few just beyond, which
  /// select() drops), by a cell search for the movers alone, sorted by owner and entry_less,
  /// each once. False when an image index does not fit the entry (the cell search reports it).
  bool mover_pairs(const Particles& p, const Periodicity& box, double list_skin, int threads,
                   const std::vector<std::uint32_t>& movers, std::vector<Extra>& extras) const;
  /// The pairs within r_i + r_j + list_skin now, from this list and the movers' pairs.
  void select(const Particles& p, const Periodicity& box, double list_skin, int threads,
              const std::vector<Extra>& extras, std::vector<std::uint32_t>& new_offsets,
              std::vector<PairEntry>& new_entries) const;
  /// A mover's search costs about what the wide list's search costs a grain, plus an index of
  /// all grains in cells per rebuild: beyond the larger of these many movers and this share of
  /// the grains the list is made anew.
  static constexpr std::size_t kMaxMovers = 128;
  static constexpr double kMoverShare = 0.25;
  /// The largest sweep_a - sweep_b of neighbouring cells (D) a build sweeps to; 0: no sweep.
  /// The lists are the same either way. Off by default: in the campaign's sheared H = 6 states
  /// a swept wide list lasts longer but costs more to make and to select from, and the run is
  /// no faster (bench/results/2026-12-22-list-sheared.md). kSweepReach: the reach for a
  /// sweep, twice the margin S - s, where the shear stops ending the list there.
  static constexpr double kSweepReach = 0.8;
  double sweep_reach = 0;
  /// Forgets the list (the grains were renumbered, or the list must be made anew).
  void clear() noexcept;

private:
  /// sweep for the grains p (cell and columns set); `reach` gets its largest neighbouring
  /// difference, 0 without a sweep.
  void make_sweep(const Particles& p, double& reach);
};

} // namespace chute::dem
