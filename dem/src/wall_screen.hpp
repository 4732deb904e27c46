#pragma once
// Which grains of each block the wall pass tests (part of ThreadWork, force_loop_work.hpp).
#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace chute::dem {

/// The walls' lists (EngineState::walls, wall_list.hpp) cut by block: block b's grains on
/// wall w are slots [wall_at[w][b], wall_at[w][b + 1]) of that wall's list. The lists hold the
/// grains that were within skin/2 of touching a wall at the list's rebuild; between rebuilds
/// no grain moves more than skin/2 across the channel (NeighbourList::needs_rebuild), so no
/// other grain can reach the wall and the wall pass tests only these. The force loop makes
/// them at its first evaluation after prepare() (it knows the walls), carrying the springs;
/// `walls_screened` says they are made for the list's rebuild positions.
struct WallScreen {
  std::array<std::vector<std::uint32_t>, 3> wall_at;
  bool walls_screened = false;
  /// How many grains of block b wall w's list holds.
  std::size_t wall_grain_count(std::size_t b, int w) const noexcept {
    return wall_at[w][b + 1] - wall_at[w][b];
  }
};

} // namespace chute::dem
