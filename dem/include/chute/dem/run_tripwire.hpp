#pragma once
// Tripwires between steps: cheap checks that stop a run which has gone wrong before it writes
// nonsense for hours. The per-grain checks (NaN/inf, a centre behind the base z < 0 or behind a
// side wall y < 0, y > W, a speed above limits.max_speed) are one fused pass over x, v and w,
// run before the first step and after every 8th step (~1 % of the stepping cost); the overlap
// check (limits.max_overlap) needs a measuring step and runs on every step that has a StepTally
// (series and sample steps, and every 64th step).
#include <cstdint>
#include <string>
#include <vector>

#include "chute/dem/simulation.hpp"

namespace chute::dem {

struct Trip {
  bool tripped = false;
  std::string reason;              ///< "nan", "behind_wall", "speed", "overlap"
  std::string message;             ///< one clear sentence for the user
  std::vector<std::size_t> grains; ///< offending grain indices (at most kMaxListed)
  std::size_t count = 0;           ///< how many grains offend in all
};

inline constexpr std::size_t kMaxListed = 100;

/// Per-grain checks on the current state.
Trip check_grains(const Simulation& sim) noexcept;
/// Largest overlap of the step that produced `tally`; lists the offending contacts' grains.
Trip check_overlap(const Simulation& sim, const StepTally& tally);

} // namespace chute::dem
