#pragma once
// The production run behind `chute dem run` as a library call, so tests can drive it in
// process (hooks, interruption) and the CLI is a thin wrapper (dem/apps/dem_commands.cpp).
//
// Run file: RUN.h5 (layout in docs/runs.md, "Run file layout"), rewritten atomically at every
// checkpoint: the new file is written as RUN.h5.tmp, flushed, fsync'ed and renamed over RUN.h5,
// so at any moment (SIGKILL included) RUN.h5 is the last complete checkpoint. RUN.xmf next to
// it lets ParaView open the particle snapshots as a time series.
//
// Exit protocol of the CLI: 0 finished; 1 tripped or failed (RunError); 2 bad input;
// 130 / 143 interrupted by SIGINT / SIGTERM after writing a checkpoint (128 + signal, the
// shell's convention, so a batch script can tell "resume me" from "done"). The library installs
// no signal handler: the CLI does (RunControl::on_start) and passes the flag they set.
#include <csignal>
#include <cstdint>
#include <functional>
#include <iosfwd>
#include <string>
#include <utility>
#include <vector>

#include "chute/dem/simulation.hpp"

namespace chute::dem {

/// One recorded state of a run of the same scene by another engine (chute dem import-lammps):
/// the grains after step `step` and what that engine measured on that step.
struct ReplayFrame {
  std::uint64_t step = 0;
  Particles grains; ///< in id order, radius and mass as that engine had them
  StepTally tally;  ///< wall forces, contacts, largest overlap; elastic energy may be NaN
  bool has_records = false;
  std::vector<ContactRecord> records; ///< every contact, when has_records (contact stresses)
};

/// A recorded trajectory that the driver replays instead of stepping: the series, the steady
/// state, the diagnostics, the summary and the run file are then made by the same code as for a
/// chute run, from the other engine's states. Frames come in increasing step order and must
/// include step 0 and every step the scene's schedule measures (series, samples, snapshots,
/// the last); other frames are skipped.
class ReplaySource {
public:
  virtual ~ReplaySource() = default;
  /// The next frame; false at the end.
  virtual bool next(ReplayFrame& frame) = 0;
  /// Attributes for /provenance (engine, engine_version, engine_command, ...).
  virtual std::vector<std::pair<std::string, std::string>> provenance() const = 0;
  /// The engine's name in messages and in /parameters@force_loop.
  virtual std::string engine() const = 0;
  /// Stepping wall time the engine reported (seconds; NaN when unknown).
  virtual double wall_seconds() const = 0;
  /// Which springs the frames' elastic energy holds (/observables/elastic_energy@includes);
  /// empty: every one, as chute's own steps.
  virtual std::string elastic_energy_includes() const { return {}; }
};

struct RunOptions {
  std::string scene_path;
  std::string output;
  std::vector<std::string> overrides;
  int threads = 0;
  std::string resume;
  bool quiet = false;
  /// Replay this trajectory instead of stepping (not owned; a fresh run only, no --resume).
  ReplaySource* replay = nullptr;
};

struct RunControl {
  double progress_interval_s = -1; ///< < 0: the scene's run.progress_interval
  bool overwrite = false;          ///< replace an existing output file
  double stop_after_time = -1;     ///< >= 0: act as on SIGTERM once t >= this (tests, --stop-after)
  /// A signal number, set asynchronously (a signal handler), that stops the run at the next
  /// whole step with a checkpoint; null: only stop_after_time stops it early.
  const volatile std::sig_atomic_t* stop_request = nullptr;
  /// Called once, when the run is set up, before its first write and first step (the CLI
  /// installs its SIGINT/SIGTERM handlers here: during setup a signal keeps its default effect).
  std::function<void()> on_start;
  /// Test hook, called after every step before the tripwires (e.g. inject a NaN).
  std::function<void(Simulation&, std::uint64_t step)> after_step;
};

struct RunOutcome {
  std::string path, state; ///< state: running (interrupted) | finished | steady
  bool steady = false;
  double steady_since = 0, time = 0;
  std::uint64_t step = 0;
  int interrupted_by = 0; ///< signal number, -1 for stop_after_time, 0 when not interrupted
  double v_l = 0, v_l_stderr = 0;
  std::size_t checkpoints = 0;
  double checkpoint_seconds = 0; ///< wall time spent writing checkpoints (this process)
  double last_file_bytes = 0;
  double wall_seconds = 0;   ///< wall time of this process's stepping loop
  /// This process's wall time split: the loop's stepping (the engine, contact records
  /// included), its diagnostic samples, and output (series rows, snapshots and every file
  /// write, checkpoint_seconds of it). stepping + diagnostics + output = wall + the writes
  /// outside the loop (the first and the last).
  double stepping_seconds = 0, diagnostics_seconds = 0;
  double output_seconds = 0;
  std::size_t diagnostic_samples = 0; ///< diagnostic samples this process took
  /// This process's Verlet list rebuilds, of them made from a new wide list (the others
  /// selected from the one held; wide_list.hpp), and near lists made (near_list.hpp).
  std::uint64_t list_rebuilds = 0, wide_list_builds = 0, near_list_builds = 0;
};

/// Runs (or resumes) a scene. Throws InputError (bad input) or RunError (tripwire, I/O).
RunOutcome run_scene(const RunOptions& options, const RunControl& control = {});

/// What RunOutcome::interrupted_by names: "SIGINT", "SIGTERM", "signal N", or "--stop-after"
/// (negative: stop_after_time).
std::string interruption_name(int interrupted_by);

} // namespace chute::dem
