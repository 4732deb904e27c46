#pragma once
// How the force loop is cut into work among threads (ThreadWork): blocks of grains, each
// thread's range of blocks and its measured speed, the reactions kept across ranges, and the
// per-list state the passes carry between evaluations (the touching flags, the walls' screens
// and the near list).
#include <algorithm>
#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "chute/dem/neighbour_list.hpp"
#include "chute/dem/simulation.hpp"
#include "force_loop_lanes.hpp"
#include "near_list.hpp"
#include "wall_screen.hpp"

namespace chute::dem {

/// How the force loop is cut into work. Each grain's force and torque are summed in one order,
/// whatever the threads: gravity, its walls (base, y = 0, y = W), its own pairs, then the
/// reactions of the pairs that list it as partner (a pair is listed by its higher grain), all
/// in list order. One thread gets that order by running blocks of grains from the first up and
/// adding each reaction as it is made: every array is read in the order it lies in memory,
/// which the hardware prefetcher follows (at 1e5 grains this runs 1.26x as fast as the mirror
/// order, pairs listed by their lower grain and blocks run from the last down). Threads take
/// contiguous ranges of blocks and do the same within their range; a reaction onto a grain below
/// the range is kept in the thread's list, in the order made, and once the ranges above have
/// finished their blocks (blocks_done) each thread adds, for its grains, the reactions kept by
/// them, which in the fixed order come last. So every thread count, and every cut of the ranges,
/// gives the serial run's bits. The cut is therefore free to follow the measured speed of each
/// thread (a vCPU of a shared machine may run 30 % slower for a while): rebalance() moves it after
/// every evaluation, and no result depends on it.
struct ThreadWork : WallScreen, NearList {
  int threads = 1;
  std::vector<std::size_t> blocks; ///< block bounds: block b is grains [blocks[b], blocks[b+1])
  /// Per block, its first list entry (offsets[blocks[b]]), which the near list's scan needs
  /// first: read from the offsets, a new cache line every block, it held up the whole block
  /// once the state is larger than the cache (at 1e6 grains 4-5 % of a step).
  std::vector<std::uint32_t> block_entry;
  std::vector<std::size_t> cut; ///< threads + 1 bounds: thread k runs blocks [cut[k], cut[k+1])
  std::vector<double> weight;   ///< per block: list entries + grains (a cost estimate)
  std::vector<double> speed;    ///< per thread: weight per second, smoothed (rebalance())
  std::vector<double> seconds;  ///< per thread: time of its range in the last evaluation
  /// A reaction onto a grain below its maker's range: the force on i (j gets -f) and the
  /// torque taken from j. Each thread keeps them in the order it makes them, in list order,
  /// which is the order each grain must receive them in.
  struct Reaction {
    std::uint32_t j;
    Vec3 f, t;
  };
  std::vector<std::vector<Reaction>> kept; ///< per thread, this evaluation's
  std::vector<ContactBatch> pairs, walls;  ///< lane buffers, per thread
  std::vector<DriftBounds> opened;         ///< per range: the bounds of the drift it opened
  /// Each grain's slab (DriftBounds) at the list's rebuild; empty when the list has no
  /// rebuild positions.
  std::vector<std::uint16_t> slab;
  const std::uint16_t* slab_of_grain() const noexcept {
    return slab.empty() ? nullptr : slab.data();
  }
  /// Per range: the evaluation (`epoch`) whose blocks it has finished. Range k's grains are
  /// written (kept reactions) and read (as partners) only by the ranges above it, so its gather
  /// and kick wait for those alone instead of a barrier of all threads: the top range never
  /// waits.
  std::vector<std::atomic<std::uint64_t>> blocks_done;
  std::uint64_t epoch = 0;
  /// Which list entries, and which walls of each grain (bit w), were touching when the forces
  /// of this state were last evaluated: a history is non-zero only there, so only contacts
  /// that just ended need their spring reset (a few stores, not one per entry apart).
  /// prepare() marks everything as touching, so the first evaluation after a rebuild or a
  /// loaded state resets every spring that is apart.
  std::vector<std::uint8_t> entry_touching, wall_touching;
  /// A block of grains holds at most this many list entries and grains: enough lanes to keep
  /// the vector units busy and to spread each block's fixed costs, few enough that the lane
  /// buffers stay in the L2 cache. In a dense bed (4.2 entries per grain) the two bounds meet
  /// (122 and 128 grains); 512 entries are faster than 256, and 1024 no faster than 512.
  static constexpr std::size_t kBlockEntries = 512, kBlockGrains = 128;
  static_assert(kBlockGrains <= 128, "NearEntry holds a grain of its block in 7 bits");

  /// Frees what prepare() makes for one list (per entry: the touching flags and the near
  /// list), before the list is rebuilt: the rebuild holds the old list and the new one at
  /// once, the run's peak of memory.
  void release_list_arrays() {
    std::vector<std::uint8_t>().swap(entry_touching);
    std::vector<std::uint64_t>().swap(near);
    std::vector<std::array<float, 3>>().swap(near_at);
    near_valid = false;
  }

  /// Cuts the blocks for the list as it is now: call after every rebuild or state load. The
  /// blocks depend on the list alone.
  void prepare(const NeighbourList& nl, std::size_t n, int nt, double near_skin_ = 0.0) {
    threads = std::max(1, nt);
    std::size_t widest = 0; // a block holds at least one grain, whatever its entry count
    for (std::size_t i = 0; i < n; ++i)
      widest = std::max<std::size_t>(widest, nl.offsets[i + 1] - nl.offsets[i]);
    const std::size_t cap = std::max(kBlockEntries, widest);
    blocks.assign(1, 0);
    block_entry.assign(1, nl.offsets.empty() ? 0 : nl.offsets[0]);
    weight.clear();
    for (std::size_t i0 = 0; i0 < n;) {
      std::size_t i1 = i0 + 1;
      while (i1 < n && i1 - i0 < kBlockGrains && nl.offsets[i1 + 1] - nl.offsets[i0] <= cap) ++i1;
      blocks.push_back(i1);
      block_entry.push_back(nl.offsets[i1]);
      weight.push_back(double(nl.offsets[i1] - nl.offsets[i0] + (i1 - i0)));
      i0 = i1;
    }
    refit(entry_touching, nl.entries.size()); // with the near list: 9 bytes an entry
    std::fill(entry_touching.begin(), entry_touching.end(), std::uint8_t(1));
    wall_touching.assign(n, 7);
    walls_screened = false;
    // NearEntry's 16 bits of entry within the block.
    near_skin = cap < (std::size_t(1) << 16) ? near_skin_ : 0.0;
    near_valid = false;
    refit(near, near_skin > 0 ? nl.entries.size() : 0);
    near_count.assign(near_skin > 0 ? blocks.size() - 1 : 0, 0);
    refit(near_at, near_skin > 0 ? n : 0);
    pairs.resize(threads);
    walls.resize(threads);
    opened.assign(threads, DriftBounds{});
    if (blocks_done.size() != std::size_t(threads))
      blocks_done = std::vector<std::atomic<std::uint64_t>>(threads);
    for (auto& d : blocks_done) d.store(0, std::memory_order_relaxed);
    epoch = 0;
    for (auto& b : pairs) b.reserve(cap);
    for (auto& b : walls) b.reserve(3 * kBlockGrains);
    if (speed.size() != std::size_t(threads)) speed.assign(threads, 1.0); // kept across rebuilds
    seconds.assign(threads, 0.0);
    recut();
    kept.resize(threads);
  }

  /// Ranges of about equal time: each thread's share of the weight in proportion to its speed.
  void recut() {
    const std::size_t nb = blocks.size() - 1;
    cut.assign(threads + 1, nb);
    cut[0] = 0;
    double total = 0, speeds = 0;
    for (double w : weight) total += w;
    for (double v : speed) speeds += v;
    double done = 0, target = 0;
    std::size_t b = 0;
    for (int k = 0; k + 1 < threads; ++k) {
      target += total * speed[k] / speeds;
      while (b < nb && done + 0.5 * weight[b] < target) done += weight[b++];
      cut[k + 1] = b;
    }
  }

  /// After an evaluation with threads: each thread's speed (weight of its range over its time),
  /// smoothed over a few evaluations so one interrupted step does not throw the cut, then recut.
  void rebalance() {
    for (int k = 0; k < threads; ++k) {
      double w = 0;
      for (std::size_t b = cut[k]; b < cut[k + 1]; ++b) w += weight[b];
      if (seconds[k] > 0 && w > 0) speed[k] = 0.7 * speed[k] + 0.3 * (w / seconds[k]);
    }
    recut();
  }
  std::size_t block_count() const noexcept { return blocks.size() - 1; }
  /// The grains of thread k's range. The integration loops use the same ranges, so a thread
  /// finds its grains' positions, velocities and forces in its own cache.
  std::size_t first_grain(int k) const noexcept { return blocks[cut[k]]; }
  std::size_t end_grain(int k) const noexcept { return blocks[cut[k + 1]]; }
  /// f(i) for the grains of the ranges thread tid of got takes (all of them when OpenMP gave
  /// fewer threads than asked for, the first ones take the missing ranges).
  template <class F>
  void for_grains_of(int tid, int got, F&& f) const {
    for (int k = tid; k < threads; k += got)
      for (std::size_t i = first_grain(k), end = end_grain(k); i < end; ++i) f(i);
  }
};

/// A spin-wait's pause (x86 `pause`: cheaper for the core and its memory pipeline).
inline void cpu_relax() noexcept {
#if defined(__x86_64__) || defined(__i386__)
  __builtin_ia32_pause();
#endif
}

} // namespace chute::dem
