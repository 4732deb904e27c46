#pragma once
// One entry of the neighbour list (PairEntry), its order within a grain, and the periods.
#include <cstdint>

namespace chute::dem {

// 12 bytes: the list is streamed every step and holds ~4 entries per grain, so its size is a
// large part of both the memory per grain and the bytes the force loop reads.
struct PairEntry {
  std::uint32_t j = 0;
  std::int32_t kx = 0;        ///< image in unwrapped coordinates (history key with j) ...
  std::int16_t ky = 0;        ///< ... across y periods (periodic-y scenes; checked at rebuilds)
  std::int8_t sx = 0, sy = 0; ///< j is seen at x_j + (sx L, sy W, 0); each is -1, 0 or 1
};
static_assert(sizeof(PairEntry) == 12);

/// The order of one grain's entries: by partner, then image (the key that carries a spring
/// across rebuilds).
inline bool entry_less(const PairEntry& a, const PairEntry& b) noexcept {
  if (a.j != b.j) return a.j < b.j;
  if (a.kx != b.kx) return a.kx < b.kx;
  return a.ky < b.ky;
}

struct Periodicity {
  double length = 0; ///< period in x
  double width = 0;  ///< period in y (when periodic_y) or wall distance
  bool periodic_y = false;
};

} // namespace chute::dem
