#pragma once
// What the two forms of `chute demo` share (demo_commands.cpp: the dataset demo, demo_sweep.cpp:
// the tiny sweep): text files, child processes (through chute_process), the calibration step
// (`chute calibrate closures` as a child), the compare suite as a child and the notebooks.
// Compiled into the executable only, like every apps/ file.
#include <sys/types.h>

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "chute/continuum/calibration.hpp"
#include "chute/continuum/grid.hpp"

namespace chute::cli::demo {
namespace fs = std::filesystem;

std::string fmt(const char* f, double v);
std::string seconds_text(double s);
std::string read_text(const fs::path& p);
/// Atomic: a temporary file renamed into place.
void write_text(const fs::path& p, const std::string& text);

/// Puts the demo's version of a file in place unless one is there. Returns true when the file
/// there differs from the demo's (the user edited it: it is used as it is).
bool place_file(const fs::path& path, const std::string& text);

/// The environment of this process, less `drop` (names), plus `add` (NAME=value).
std::vector<std::string> environment(const std::vector<std::string>& drop,
                                     const std::vector<std::string>& add);

/// A child process: `program args...`, stdin from /dev/null, stdout to `out`, stderr to `err`
/// (or to `out` when `err` is empty), both truncated.
struct Child {
  std::string program;
  std::vector<std::string> args;
  std::vector<std::string> env;
  fs::path out, err;
};

/// Starts a child; -1 when it could not be started (`why` says why).
pid_t start_child(const Child& c, std::string& why);

/// Runs a child to its end. Returns its exit status (128 + signal when killed), or -1 when it
/// could not be started (`why` says why). `tick`, when given, is called about twice a second
/// while the child runs (the dataset demo shows its DEM run's progress from there).
int run_child(const Child& c, std::string* why = nullptr, const std::function<void()>& tick = {});

/// "chute X could not be started (why)" / "chute X ended with exit status N (log)".
std::string child_failure(const std::string& what, int rc, const std::string& why,
                          const fs::path& log);

/// The lines of a child's log that carry its verdict: chute's "chute: error: ..." and
/// "chute: run failed: ..." lines (main's messages for exit codes 2 and 1).
std::vector<std::string> verdict_lines(const fs::path& log);

void heading(int step, int steps, const std::string& what);

/// `chute calibrate closures RUNS -o FILE --allow-partial`, as a child. When the fits are not
/// usable (short runs), FILE is written without tables, which every reader takes as the paper's
/// constants.
struct CalibrationOutcome {
  std::string spec = "paper"; ///< for compare and predict: the file, or "paper"
  bool calibrated = false;
  std::string summary;
};
CalibrationOutcome calibrate(const fs::path& file, const fs::path& log,
                             const std::vector<std::string>& run_files,
                             std::vector<std::string>& broken);

/// `chute compare --calib SPEC --json RUNS` as a child: the JSON to `json`, messages to `log`.
/// Exit 1 (runs that miss the tolerance) is a result, not a broken step.
void compare_child(const std::string& spec, const std::vector<std::string>& run_files,
                   const fs::path& json, const fs::path& log, std::vector<std::string>& broken);

/// The notebooks (notebooks/<name>.ipynb), executed by one nbconvert call (one interpreter
/// start for all), each writing <name>_*.png into `figures`.
struct NotebookRun {
  std::vector<std::string> names;
  std::vector<std::string> env; ///< NAME=value, added to this process's environment
  fs::path figures, executed;   ///< PNGs; the executed notebooks and the log
  std::function<void()> tick;   ///< called while nbconvert runs
};
/// The directory of the notebooks: CHUTE_NOTEBOOKS, else the source tree's notebooks/.
fs::path notebook_dir();
/// Returns the PNGs written; `skipped` says why when the figures were not drawn (no python3 with
/// nbconvert, no notebooks); a notebook that fails is a broken step.
std::vector<fs::path> figures(const NotebookRun& run, std::vector<std::string>& broken,
                              std::string& skipped);

/// The reduced model over an (H, theta) grid (continuum::predict_grid, as `chute predict
/// --holdup-grid`): its table and phase map to `txt`, its JSON to `json` (none when `json` is
/// empty); prints the phase map, indented.
continuum::GridResult predict_map(const continuum::Calibration& calib,
                                  const continuum::GridRequest& req, const fs::path& json,
                                  const fs::path& txt);

/// `chute demo --sweep` and `--quick` (demo_sweep.cpp): the pipeline on a tiny sweep.
struct SweepDemoOptions {
  std::string out = "chute_demo_sweep";
  int workers = 1;
  bool quick = false;
};
void run_sweep_demo(const SweepDemoOptions& o);

} // namespace chute::cli::demo
