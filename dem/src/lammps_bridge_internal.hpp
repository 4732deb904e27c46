#pragma once
// What export and import of the LAMMPS bridge share (chute/dem/lammps_bridge.hpp): the folder's
// file names and the measurement schedule, computed as the run driver computes it.
#include <cstdint>
#include <string>
#include <vector>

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
// Resuming (run.checkpoint_interval > 0): LAMMPS runs in segments of the interval and writes a
// restart after each to the two files in turn, so one is whole while the other is written; the
// resume input reads one (-var restart FILE -var first_segment K) and appends to the dumps.
inline constexpr const char* kResumeInput = "in.resume.lmp";
inline constexpr const char* kRestarts[2] = {"restart.a", "restart.b"};
inline constexpr long long kFormatVersion = 1;

/// The steps a duration-mode run measures (run_schedule.cpp's rules).
struct Schedule {
  double dt = 0;
  std::uint64_t end_step = 0, series_every = 1, sample_every = 1, snapshot_every = 0;
  std::uint64_t average_start = 0;
  std::uint64_t checkpoint_every = 0; ///< LAMMPS restart interval in steps; 0: none
  bool measures(std::uint64_t step) const; ///< a series, sample or snapshot step, or the last
};
Schedule schedule_of(const Scene& scene, double dt);

/// One frame of a LAMMPS text dump: its step and where it starts (byte offset).
struct DumpFrame {
  std::uint64_t step = 0;
  std::uint64_t offset = 0;
};
/// The whole frames of a dump (custom: "NUMBER OF ATOMS", local: "NUMBER OF ENTRIES"), in file
/// order, and in `end` the offset where the whole frames end (a torn last frame starts there).
std::vector<DumpFrame> dump_frames(const std::string& path, std::uint64_t& end);

} // namespace chute::dem::lammps
