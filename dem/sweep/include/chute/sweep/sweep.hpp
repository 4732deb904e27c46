#pragma once
// `chute sweep run|status|index`: a grid of DEM runs, each a child `chute dem run`, scheduled on
// a local pool of workers or, under mpirun/srun, over MPI ranks (rank 0 schedules and works;
// a rank asks for the next run when one of its runs ends). Restartable by rerunning the same
// command. File layout and restart rules: chute/sweep/state.hpp; the index: index.hpp.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "chute/runfile/summary.hpp"
#include "chute/sweep/grid.hpp"
#include "chute/sweep/index.hpp"
#include "chute/sweep/state.hpp"

namespace chute::sweep {

struct SweepOptions {
  std::string grid_path;
  std::string out_dir;            ///< "" : <grid stem>.sweep next to the grid
  int workers = 1;                ///< concurrent child runs per rank (local: in all)
  int threads = 0;                ///< > 0: each run's OpenMP threads (overrides run.threads)
  bool dry_run = false;           ///< validate and print the plan; write and run nothing
  bool retry_failed = false;      ///< start failed runs again
  std::vector<std::string> only;  ///< non-empty: run only these ids, in this order
  bool force = false;             ///< accept a grid that changed since the sweep was created
  double lock_wait_seconds = 600; ///< how long to wait for runs an earlier sweep left running
  double poll_seconds = 0.05;     ///< scheduler loop period
};

struct SweepResult {
  int exit_code = 0;               ///< 0 all done, 1 some failed, 128 + signal when stopped
  bool root = true;                ///< false on MPI ranks > 0 (they have nothing to report)
  std::vector<std::string> failed; ///< run ids, with their logs
  std::string dir;
};

/// Runs (or resumes) a sweep. Throws InputError (a bad grid, a changed grid, a busy directory).
SweepResult run_sweep(const SweepOptions& options);

/// One run of a sweep, as found on disk.
struct RunView {
  Combination combination;
  RunStatus status = RunStatus::Pending;
  std::optional<RunRecord> record;
  std::optional<runfile::RunSummary> summary;
};

struct SweepView {
  Grid grid; ///< from DIR/grid.toml (the base is not read)
  SweepPaths paths;
  std::string grid_source; ///< the grid file the sweep was made from
  std::vector<RunView> runs;
};

/// Reads a sweep directory: its grid, every run's record, run file and lock.
SweepView inspect_sweep(const std::filesystem::path& dir);
bool is_sweep_dir(const std::filesystem::path& dir);

std::string status_text(const SweepView& view);
std::string status_json(const SweepView& view);

/// The index entries of a sweep, file paths relative to `index_dir`.
std::vector<IndexEntry> sweep_entries(const SweepView& view,
                                      const std::filesystem::path& index_dir);
std::vector<std::string> vary_keys(const Grid& grid);

/// `chute sweep index PATHS... [-o OUTDIR]`: one sweep directory (with its varied columns), or
/// any run files and directories of run files (searched recursively; no varied columns).
/// Returns the number of rows written.
std::size_t write_index_for(const std::vector<std::string>& paths, const std::string& out_dir,
                            std::filesystem::path* written_dir = nullptr,
                            const std::string& markdown = "");

} // namespace chute::sweep
