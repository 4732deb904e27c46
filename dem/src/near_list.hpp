#pragma once
// The force loop's near list (part of ThreadWork, force_loop_work.hpp).
#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "chute/dem/neighbour_list.hpp"
#include "chute/dem/particles.hpp"
#include "chute/dem/vec3.hpp"

namespace chute::dem {

/// The near list: the list entries whose pair was, when it was made, within near_skin of
/// touching. Between rebuilds of the Verlet list no pair comes closer by more than its skin,
/// so the force loop scans all entries; the near list is the same bound for a smaller skin,
/// made by a scan of all entries (any evaluation with refresh_near) and held while every
/// grain stays within near_skin/2 (with the common streamwise shift of needs_rebuild()) of
/// where it was then: meanwhile the force loop scans only those, the same lanes in the same
/// order, so the same bits. A dense bed has 4.2 entries per grain within the default skin
/// and 2.8 within 0.02 of touching (2.3 touching). Block b's entries are
/// near[offsets[blocks[b]] .. + near_count[b]), each a NearEntry.
struct NearList {
  double near_skin = 0;            ///< 0: no near list, every evaluation scans all entries
  bool near_valid = false;         ///< made for this list and these blocks
  std::vector<std::uint64_t> near; ///< one slot per list entry
  std::vector<std::uint32_t> near_count;
  /// One near-list entry in 8 bytes: the list entry and the grain, counted from the block's
  /// first (16 and 7 bits: a block holds fewer than 2^16 entries, else prepare() turns the near
  /// list off, and ThreadWork::kBlockGrains grains), the image shifts sx + 1 and sy + 1 (2 bits each), and
  /// the partner j in the upper half, so the scan reads no list entry.
  struct NearEntry {
    std::uint32_t entry, grain, j;
    int sx, sy;
    static std::uint64_t pack(std::uint32_t entry, std::uint32_t grain, std::uint32_t j, int sx,
                              int sy) noexcept {
      return std::uint64_t(entry | grain << 16 | std::uint32_t(sx + 1) << 23 |
                           std::uint32_t(sy + 1) << 25) |
             std::uint64_t(j) << 32;
    }
    static NearEntry unpack(std::uint64_t q) noexcept {
      const std::uint32_t lo = std::uint32_t(q);
      return {lo & 0xffffu, (lo >> 16) & 0x7fu, std::uint32_t(q >> 32), int((lo >> 23) & 3u) - 1,
              int((lo >> 25) & 3u) - 1};
    }
  };

  /// Per grain, x - x_at_rebuild when the near list was made, in single precision: 12 bytes,
  /// not 24, of the bytes per grain. near_eps bounds the rounding (near_holds()).
  std::vector<std::array<float, 3>> near_at;
  double near_eps = 0;
  std::uint64_t near_made = 0; ///< how often the near list was made (kept across prepare())
  /// Whether an evaluation that scans every entry makes the near list too. Not after one made
  /// went unused (remade at the next evaluation: in a fast, dilute flow some grain moves
  /// near_skin/2 every step, and making the list costs more than scanning it saves): then the
  /// next 1, 2, 4 ... 64 such evaluations make none, until one made serves again. The lanes
  /// are the same either way, so no bit depends on it. Call once per such evaluation;
  /// near_used() at each evaluation that scans the near list.
  bool near_wanted() noexcept {
    if (near_pending_) {
      near_pending_ = false;
      near_backoff_ = near_served_ ? 0u : std::min(64u, std::max(1u, 2 * near_backoff_));
      near_skip_ = near_backoff_;
    }
    if (near_skip_ > 0) {
      --near_skip_;
      return false;
    }
    near_pending_ = true;
    near_served_ = 0;
    return true;
  }
  void near_used() noexcept { ++near_served_; }
  /// True when the near list still holds for the bounds of x - x_at_rebuild - near_at that the
  /// drift gathered (lo, hi: streamwise range; yz2: largest transverse square) or, failing
  /// that, for the exact test over the grains (within_shifted); NaN positions fail both.
  bool near_holds(double lo, double hi, double yz2, const Particles& p, const std::vector<Vec3>& x0,
                  int nt) const noexcept {
    if (!near_valid) return false;
    const double lim = 0.5 * near_skin - near_eps;
    if (!(lim > 0)) return false;
    if (surely_within(lo, hi, yz2, lim)) return true;
    const auto d = [&](long i) { return since_near(p.x[i] - x0[i], i); };
    return within_shifted(long(p.size()), d, (1.0 - 1e-9) * lim * lim, true, nt);
  }
  /// Grain i's displacement since the near list was made, from its displacement d since the
  /// list's rebuild (the drift's bounds and near_holds() both take it from here).
  Vec3 since_near(const Vec3& d, std::size_t i) const noexcept {
    return d - Vec3{near_at[i][0], near_at[i][1], near_at[i][2]};
  }

private:
  bool near_pending_ = false; ///< a near list was made and not yet judged (near_wanted())
  std::uint32_t near_served_ = 0, near_backoff_ = 0, near_skip_ = 0;
};

} // namespace chute::dem
