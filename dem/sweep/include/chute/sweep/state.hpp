#pragma once
// Where a sweep keeps its files and how it decides, run by run, what to do on (re)start. The
// decision is a pure function of what is on disk, so a sweep killed at any moment restarts from
// the same command: finished runs are kept, interrupted ones resumed from their checkpoint.
//
//   DIR/grid.toml           the grid's text when the sweep was created (a changed grid is refused)
//   DIR/index.csv, .h5      the index (rewritten after every finished run)
//   DIR/.lock               held by the running sweep (one sweep per directory)
//   DIR/runs/<id>.toml      the run's full scene      DIR/runs/<id>.h5    the run file
//   DIR/runs/<id>.log       the child's output        DIR/runs/<id>.state the sweep's record
//   DIR/runs/<id>.lock      held by the run's child process while it lives
//   DIR/runs/<id>.seg<k>.h5 the run's k-th tripped segment, when a [stiffen] ladder took it on
#include <filesystem>
#include <limits>
#include <optional>
#include <string>
#include <vector>

namespace chute::sweep {

struct SweepPaths {
  std::filesystem::path dir;
  std::filesystem::path runs() const { return dir / "runs"; }
  std::filesystem::path grid() const { return dir / "grid.toml"; }
  std::filesystem::path index_csv() const { return dir / "index.csv"; }
  std::filesystem::path index_h5() const { return dir / "index.h5"; }
  std::filesystem::path lock() const { return dir / ".lock"; }
  std::filesystem::path scene(const std::string& id) const { return runs() / (id + ".toml"); }
  std::filesystem::path run_file(const std::string& id) const { return runs() / (id + ".h5"); }
  std::filesystem::path log(const std::string& id) const { return runs() / (id + ".log"); }
  std::filesystem::path record(const std::string& id) const { return runs() / (id + ".state"); }
  std::filesystem::path run_lock(const std::string& id) const { return runs() / (id + ".lock"); }
  std::filesystem::path segment(const std::string& id, int k) const {
    return runs() / (id + ".seg" + std::to_string(k) + ".h5");
  }
  /// The run's segments on disk, seg1, seg2, ... up to the first missing one.
  int segments(const std::string& id) const;
};

/// `<grid stem>.sweep` next to the grid file.
std::filesystem::path default_sweep_dir(const std::string& grid_path);

enum class RunStatus { Pending, Running, Done, Failed, Interrupted };
const char* status_name(RunStatus s) noexcept;

/// The sweep's record of a run (runs/<id>.state, TOML), written by the scheduler.
struct RunRecord {
  RunStatus status = RunStatus::Pending;
  int rank = -1;
  std::string host;
  std::string started, ended; ///< ISO-8601 UTC
  double wall_seconds = std::numeric_limits<double>::quiet_NaN();
  int exit_code = -1; ///< the child's exit status, 128 + signal when killed; -1 unknown
  int attempts = 0;
  std::string message;
};
std::optional<RunRecord> read_record(const std::filesystem::path& path); // nullopt: none/unreadable
void write_record(const std::filesystem::path& path, const RunRecord& r); // atomic (tmp + rename)

/// What the run file says.
struct RunFileState {
  bool exists = false;
  bool readable = false;   ///< a chute run file whose summary could be read
  std::string state;       ///< running | finished | steady | tripped ("" when unreadable)
  std::string error;       ///< why it is unreadable
  std::string trip_reason; ///< /tripwire reason of a tripped file (overlap, speed, nan, ...)
  double stiffness = std::numeric_limits<double>::quiet_NaN(); ///< its contact.stiffness
};
RunFileState probe_run_file(const std::filesystem::path& path);

enum class Action {
  Skip,      ///< done, or failed and not retried
  Fresh,     ///< chute dem run <id>.toml -o <id>.h5
  Resume,    ///< chute dem run --resume <id>.h5
  Overwrite, ///< chute dem run <id>.toml -o <id>.h5 --overwrite (a failed run retried)
  Stiffen,   ///< a run that tripped the overlap guard goes on at the next k_n of the ladder:
             ///< <id>.h5 becomes <id>.seg<k>.h5, and chute dem run <id>.toml -o <id>.h5
             ///< --set contact.stiffness=K --set initial.run_file=<id>.seg<k>.h5
};
const char* action_name(Action a) noexcept;

struct Decision {
  Action action = Action::Fresh;
  RunStatus status = RunStatus::Pending; ///< the run's status before this start
  std::string reason;
  double stiffness = std::numeric_limits<double>::quiet_NaN(); ///< Stiffen: the new k_n
  bool from_segment = false; ///< Stiffen: go on from the last segment (the run file is missing)
};
/// The [stiffen] ladder's next value above `k`, or NaN when there is none.
double next_stiffness(const std::vector<double>& ladder, double k) noexcept;

/// What to do with a run on (re)start:
///  - finished/steady run file: skip (done);
///  - tripped or unreadable run file, or a record saying failed: skip (failed), or with
///    `retry_failed` start again (a checkpointed run that failed for another reason resumes);
///  - a running (checkpointed) run file otherwise: resume (interrupted);
///  - no run file: start (pending, or a run killed before its first write).
/// `scene_changed` (with --force): the run's scene is not the one its file was made with, so it
/// starts from scratch whatever its state.
///  - with a [stiffen] ladder, a run file (or, when none, its last segment) that tripped the
///    overlap guard below the ladder's top: stiffen, whatever `retry_failed` says.
Decision decide(const RunFileState& file, const std::optional<RunRecord>& record, bool retry_failed,
                bool scene_changed = false, const std::vector<double>& ladder = {},
                const RunFileState& last_segment = {});

/// The status of a run as shown by `sweep status` and the index. `running_now`: its child holds
/// the run lock.
RunStatus current_status(const RunFileState& file, const std::optional<RunRecord>& record,
                         bool running_now);

/// The status of a run whose child just ended with waitpid status `wait_status`, given what its
/// run file says now.
RunStatus outcome_status(int exit_code, const RunFileState& after);

/// True when some process holds an flock on `path` (the file is not created).
bool lock_held(const std::filesystem::path& path);

} // namespace chute::sweep
