#pragma once
// What export and import of the LAMMPS bridge share (chute/dem/lammps_bridge.hpp): the folder's
// file names and the measurement schedule, computed as the run driver computes it.
#include <cstdint>

#include "chute/dem/scene.hpp"

namespace chute::dem::lammps {

inline constexpr const char* kInput = "in.chute.lmp";
inline constexpr const char* kData = "packing.data";
inline constexpr const char* kSteps = "dump_steps.txt";
inline constexpr const char* kScene = "scene.toml";
inline constexpr const char* kManifest = "export.toml";
inline constexpr const char* kDump = "grains.dump";
inline constexpr const char* kPairs = "pairs.dump";
inline constexpr const char* kInfo = "lammps.info";
inline constexpr long long kFormatVersion = 1;

/// The steps a duration-mode run measures (run_schedule.cpp's rules).
struct Schedule {
  double dt = 0;
  std::uint64_t end_step = 0, series_every = 1, sample_every = 1, snapshot_every = 0;
  std::uint64_t average_start = 0;
  bool measures(std::uint64_t step) const; ///< a series, sample or snapshot step, or the last
};
Schedule schedule_of(const Scene& scene, double dt);

} // namespace chute::dem::lammps
