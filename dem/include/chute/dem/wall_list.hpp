#pragma once
// The walls' Verlet lists: for the base (z = 0) and the side walls (y = 0, y = W), the grains
// that can touch the wall before the neighbour list's next rebuild, with the tangential springs
// of their wall contacts. A wall is the pair law's other body with infinite radius and mass
// (contact_law.hpp), so its history is kept like the pairs': next to the list that names the
// contact, one spring per listed grain. Only grains near a wall are listed: in the W = 6.8
// channel of the N sweep about half the grains, once each, 28 bytes a listed grain instead of
// 72 bytes a grain for three dense per-wall arrays; and the force loop reads the springs in the
// order they lie in memory.
#include <array>
#include <cstdint>
#include <vector>

#include "chute/dem/particles.hpp"

namespace chute::dem {

enum WallId : int { kBase = 0, kWallLow = 1, kWallHigh = 2 };

/// How far grain (x, r) reaches into wall w (> 0: touching): r - z, r - y and r - (W - y), each
/// exactly. One function for the lists and the force loop's lanes.
CHUTE_INLINE double wall_overlap(int w, const Vec3& x, double r, double W) noexcept {
  const double coord = w == kBase ? x.z : x.y;
  const double c0 = w == kWallHigh ? W : 0.0, c1 = w == kWallHigh ? -1.0 : 1.0;
  return r - (c0 + c1 * coord);
}

struct WallList {
  std::array<std::vector<std::uint32_t>, 3> grain; ///< per wall, ascending
  std::array<std::vector<Vec3>, 3> spring;         ///< per listed grain; empty: no history

  /// Lists, for each wall w < walls, every grain that at positions x reaches within `reach` of
  /// touching it (a NaN position counts: the tripwire reports it), and carries the springs of
  /// grains listed before; a grain new to a list starts at zero. A grain dropped from a list
  /// cannot be touching its wall (it is farther than `reach`), so its spring is zero already.
  /// Walls from `walls` up get empty lists.
  void remake(const Particles& p, const std::vector<Vec3>& x, double W, int walls, double reach,
              bool history);
  /// Grain i's spring on wall w, or null when i is not listed there (or there is no history).
  const Vec3* find(int w, std::uint32_t i) const noexcept;
  Vec3* find(int w, std::uint32_t i) noexcept;
  /// The grains renumbered, grain i becoming new_of[i]: each list re-sorted, springs with them.
  void relabel(const std::vector<std::uint32_t>& new_of);
  std::size_t size() const noexcept { return grain[0].size() + grain[1].size() + grain[2].size(); }
};

} // namespace chute::dem
