#pragma once
// Cell lists + Verlet lists with a skin, periodic in x (and in y when the scene says so), with
// z unbounded: cells are found by sorting hashed cell keys, so memory scales with the number of
// grains, never with the height of the highest one.
//
// Each pair appears once (j > i), with the periodic image of j it interacts through. Contact
// history lives here, next to the list entries, keyed by (j, k) where k = s - img_j + img_i is
// the image index in unwrapped coordinates: it does not change when a grain is wrapped across
// the seam, so a sliding contact keeps its spring across the seam and across rebuilds.
#include <cstdint>
#include <vector>

#include "chute/dem/particles.hpp"

namespace chute::dem {

struct PairEntry {
  std::uint32_t j = 0;
  std::int32_t sx = 0, sy = 0; ///< j is seen at x_j + (sx L, sy W, 0)
  std::int32_t kx = 0, ky = 0; ///< image in unwrapped coordinates (history key with j)
};

struct Periodicity {
  double length = 0;      ///< period in x
  double width = 0;       ///< period in y (when periodic_y) or wall distance
  bool periodic_y = false;
};

class NeighbourList {
public:
  /// Wraps positions into the periodic box (updating image counters), rebuilds the list with
  /// cut-off r_i + r_j + skin, and carries the tangential history of surviving pairs over.
  void rebuild(Particles& p, const Periodicity& box, double skin, bool keep_history);
  /// True when some grain moved more than skin/2 since the last rebuild.
  bool needs_rebuild(const Particles& p) const noexcept;

  std::vector<std::uint32_t> offsets; ///< entries of grain i: [offsets[i], offsets[i+1])
  std::vector<PairEntry> entries;
  std::vector<Vec3> history;          ///< tangential spring per entry (empty when frictionless)
  std::vector<Vec3> x_at_rebuild;
  double skin = 0.2;
  std::uint64_t rebuild_count = 0;

private:
  std::vector<std::pair<std::int64_t, std::uint32_t>> keyed_;
};

} // namespace chute::dem
