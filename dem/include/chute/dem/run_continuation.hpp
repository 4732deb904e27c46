#pragma once
// A run that starts from another run's state (scene key initial.run_file): the grains,
// spins and contact springs of the source file's /checkpoint, under this scene's physics.
// Two uses: a run that tripped the overlap guard goes on at a stiffer k_n (chute sweep's
// [stiffen] ladder), and a flow is continued to a neighbouring angle (hysteresis checks).
//
// The source must describe the same channel (length, width or y-period, grain count); a list
// made for another contact.skin is rebuilt at the first step, its springs carried. The
// tangential springs are carried as displacements, so their force scales with the new k_t
// (and each is capped by the new Coulomb bound at its next evaluation); the normal force of a
// touching pair follows its overlap at the new k_n. The first half kick uses the forces saved
// with the checkpoint, the source law's, for half a step. The clock starts at 0; /initial
// records the source and `time_offset`, the time since rest of this file's t = 0 (the sum of
// the chain's source times), so a chain of files makes one V_L(t) from rest.
#include <hdf5.h>

#include <optional>
#include <string>

#include "chute/dem/scene.hpp"
#include "chute/dem/simulation.hpp"

namespace chute::dem {

struct ContinuationSource {
  std::string path;         ///< the source run file, absolute
  std::string state;        ///< its state: running | tripped | steady | finished
  std::string code_version; ///< the chute that wrote it
  std::string scene_toml;   ///< its scene
  std::string trip_reason;  ///< its /tripwire reason, "" when it did not trip
  double time = 0;          ///< its clock at the checkpoint
  double stiffness = 0, angle_deg = 0;
  double time_offset = 0; ///< time since rest of this run's t = 0 (source's offset + time)
  long long step = 0;     ///< its step at the checkpoint
  /// Steps at the start in which the overlap guard ignores overlaps the source already had
  /// (two collision times: the inherited overlaps of a tripped state resolve within one).
  long long overlap_grace_steps = 0;
  double inherited_overlap = 0; ///< the source's largest overlap at the checkpoint [D]
};

/// Reads and checks the source named by scene.run_file; returns the state to load (step and
/// clock set to 0) and fills `src`. Throws InputError naming the file and what differs.
EngineState load_continuation(const Scene& scene, double dt, ContinuationSource& src);

/// /initial of a run file: the source's provenance (absent for a run from a fresh packing).
void write_continuation(hid_t file, const ContinuationSource& src);
std::optional<ContinuationSource> read_continuation(hid_t file);

} // namespace chute::dem
