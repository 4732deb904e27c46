#pragma once
// LAMMPS as another engine for chute's scenes (docs/cluster.md, "One large run in LAMMPS").
//
// export_lammps writes a folder that LAMMPS runs as is (`lmp -in in.chute.lmp`, or
// `mpirun -np K lmp -in in.chute.lmp`), the same scene as `chute dem run` would step:
//   in.chute.lmp     the input: chute's derived contact constants per contact type
//                    (pair gran/hooke/history, fix wall/gran hooke/history: the dashpot on m_eff,
//                    LAMMPS's conventions, which are chute's), the base and each side wall as its
//                    own fix (per-wall forces and springs, as chute keeps them), gravity, dt
//   packing.data     the initial grains (the scene's packing: same seed, same grains)
//   dump_steps.txt   the steps chute's schedule measures (series, samples, snapshots, end)
//   scene.toml       the validated scene, every key filled in
//   export.toml      the manifest: schedule, constants, accepted differences, versions
// LAMMPS dumps grains.dump (id, radius, mass, x, v, omega, images and each wall's contact with
// each grain: flag, force, contact point; 17 digits) on those steps, pairs.dump (every touching
// pair and its force, for the contact stress; when the scene has "fields") and lammps.info (its
// version and ranks).
//
// import_lammps streams grains.dump frame by frame through chute's own run driver
// (ReplaySource, run_session.hpp): the series, steady-state verdict, fields and summary of the
// run file come from the code that makes them for a chute run; /provenance names LAMMPS.
//
// What LAMMPS (the version below) cannot express is refused with the exact difference, never
// exported silently (lammps_differences).
#include <cstdint>
#include <string>
#include <vector>

#include "chute/dem/run_session.hpp"
#include "chute/dem/scene.hpp"

namespace chute::dem {

/// The LAMMPS the exported input is written for and checked against: Debian 12's `lammps`.
inline constexpr const char* kLammpsTarget = "29 Sep 2021 - Update 2";

/// A difference between a scene and what LAMMPS can run. `acceptable` ones may be exported when
/// the user accepts them by name (--accept NAME); the others are refused.
struct LammpsDifference {
  std::string name;    ///< e.g. "wall_limit_damping"
  std::string key;     ///< the scene key involved
  std::string message; ///< what differs, exactly
  bool acceptable = false;
};

/// Every difference between `scene` and its LAMMPS export.
std::vector<LammpsDifference> lammps_differences(const Scene& scene);

struct LammpsExportOptions {
  std::vector<std::string> accept; ///< names of acceptable differences to export anyway
  bool overwrite = false;          ///< replace the export files in an existing folder
};

struct LammpsExportReport {
  std::string dir;
  std::vector<std::string> files;    ///< written, relative to dir
  std::vector<std::string> accepted; ///< the differences exported anyway (messages)
  std::size_t grains = 0;
  std::uint64_t steps = 0, frames = 0; ///< frames: dumps LAMMPS will write, step 0 included
  double dt = 0;
};

/// Writes the export folder `dir` (created when missing). Throws InputError on a difference not
/// accepted, naming the key, the value and what LAMMPS allows.
LammpsExportReport export_lammps(const Scene& scene, const std::string& dir,
                                 const LammpsExportOptions& options = {});

/// What a previous LAMMPS run left in an export folder (chute dem run-lammps goes on from it).
struct LammpsFolderState {
  bool same_export = false; ///< the folder holds this scene's export, in this chute's format
  bool finished = false;    ///< the dumps hold every frame: only the import is left
  std::vector<std::string> restarts; ///< LAMMPS restart files present (whole or torn: ask lmp)
  std::uint64_t checkpoint_every = 0; ///< the restarts' interval in steps (segments of the run)
};
LammpsFolderState lammps_folder_state(const Scene& scene, const std::string& dir);

/// Cuts the folder's dumps after their last frame at or before `step` (a restart's step: what
/// follows, a torn frame included, the resumed run writes again). False, with `why`, when the
/// dumps lack a frame up to `step`; nothing is changed then.
bool lammps_prepare_resume(const Scene& scene, const std::string& dir, std::uint64_t step,
                           std::string& why);

struct LammpsImportOptions {
  bool overwrite = false;
  bool quiet = false;
};

/// Reads an export folder after LAMMPS ran in it and writes the chute run file `output`.
/// Throws InputError naming the file, the line and what is wrong.
RunOutcome import_lammps(const std::string& dir, const std::string& output,
                         const LammpsImportOptions& options = {});

} // namespace chute::dem
