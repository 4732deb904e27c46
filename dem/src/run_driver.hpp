#pragma once
// The run driver behind run_scene() (chute/dem/run_session.hpp): its state and its members,
// defined by concern across
//   run_driver.cpp        the run file: layout (docs/runs.md, "Run file layout") and commits
//   run_atomic_write.cpp  a commit's write-then-rename, so RUN.h5 is always a whole checkpoint
//   run_schedule.cpp      a fresh run's setup, the measurement schedule and the step loop
//   run_resume.cpp        continuing a run file (--resume)
//   run_series.cpp        the observables series and the steady-state decisions taken on it
//   run_tripwire.cpp      a tripped run's checkpoint and error
//   run_progress.cpp      the progress line's interval
//   run_replay.cpp        another engine's recorded run replayed through the same schedule
#include <hdf5.h>

#include <array>
#include <chrono>
#include <csignal>
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "chute/dem/diagnostics/diagnostics.hpp"
#include "chute/dem/io/h5.hpp"
#include "chute/dem/run_continuation.hpp"
#include "chute/dem/run_session.hpp"
#include "chute/dem/run_steady.hpp"
#include "chute/dem/run_tripwire.hpp"
#include "chute/runfile/summary.hpp"

namespace chute::dem::driver {

inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

struct SeriesRow {
  std::uint64_t step = 0;
  double time = 0, v_l = 0, ek_trans = 0, ek_rot = 0, elastic = 0;
  std::int64_t pair_contacts = 0, wall_contacts = 0, springs_inexact = 0;
  std::array<Vec3, 3> force{};
  double mean_height = 0, max_overlap = 0, elastic_inexact = 0;
};

struct Snapshot {
  std::uint64_t step = 0;
  double time = 0;
  std::vector<Vec3> x, v, w;
  std::vector<std::int32_t> image; // N x 3 (img_x, img_y, 0)
  std::vector<std::int64_t> id;
};

/// Where a run's wall time went (seconds): stepping (the engine, with the contact records a
/// sample needs), diagnostics (the samples) and output (series rows, snapshots, file writes).
struct TimeSplit {
  double stepping = 0, diagnostics = 0, output = 0;
};

/// The driver's own state, saved with each checkpoint (/checkpoint/driver).
struct DriverState {
  bool steady = false;
  double steady_since = kNaN;
  std::int64_t average_start = -1; ///< step the averaging window opened at; -1: not yet
  std::uint64_t end_step = 0;
  bool fallback_average = false;  ///< until_steady hit the cap without a steady state
  std::vector<double> vl_samples; ///< V_L at each diagnostic sample
  /// Times at which a steady state was latched and then refused, its average having drifted.
  std::vector<double> rejected_steady;
  double wall_seconds = 0; ///< stepping wall time, all sessions
  /// The split of all sessions that measured it (files of chute before 2026-12-22 did not).
  TimeSplit split;
  long long resumes = 0;
  std::string first_start, first_command, first_host;
  /// One line per session that stepped this file: "start time, code version, host".
  std::string sessions;
};

class Driver {
public:
  Driver(const RunOptions& o, const RunControl& c)
      : opt_(o), ctl_(c), stop_(c.stop_request ? c.stop_request : &no_stop_) {}
  RunOutcome run();

private:
  /// `given`: the first state (a replay's step 0) instead of the scene's initial packing.
  void setup_fresh(Particles* given = nullptr);
  RunOutcome replay();
  /// The first step after `after` that the schedule measures (series, sample, snapshot) or
  /// ends at.
  std::uint64_t next_scheduled(std::uint64_t after) const;
  void setup_resume();
  void schedule();
  SeriesRow measure(const StepTally& t) const;
  Snapshot snapshot() const;
  bool averaging_at(std::uint64_t k) const {
    return ds_.average_start >= 0 && k > static_cast<std::uint64_t>(ds_.average_start) &&
           (k - static_cast<std::uint64_t>(ds_.average_start)) % n_sample_ == 0;
  }
  void on_series(std::uint64_t k);
  /// At the end of an until_steady average: refuse the steady state if the window drifted
  /// (window_drifts) and go on looking for one. True when it was refused.
  bool refuse_drifting_average(std::uint64_t k);
  runfile::RunSummary make_summary(const std::string& state, bool final) const;
  void commit(const std::string& state, bool final, const Trip* trip = nullptr);
  void write_static(hid_t f) const;
  void write_observables(hid_t f) const;
  void write_particles(hid_t f, const std::vector<Snapshot>& snaps) const;
  void read_series(hid_t f);
  [[noreturn]] void trip(const Trip& t);
  double target_time() const;

  RunOptions opt_;
  RunControl ctl_;
  std::string path_;
  std::optional<Scene> scene_;
  DerivedContacts contacts_;
  std::unique_ptr<Simulation> sim_;
  std::unique_ptr<Diagnostics> diag_;
  DriverState ds_;
  SteadyCriterion crit_;
  std::vector<SeriesRow> series_;
  std::vector<Snapshot> pending_;
  std::vector<std::pair<std::uint64_t, double>> committed_snaps_; // step, time in the file
  bool have_file_ = false;                 // path_ holds a file this run wrote (or resumed)
  std::optional<ContinuationSource> cont_; // initial.run_file: where the first state came from
  std::uint64_t n_series_ = 1, n_snap_ = 0, n_sample_ = 1, n_ckpt_ = 0;
  std::uint64_t cap_step_ = 0, avg_steps_ = 0;
  std::string session_start_;
  RunOutcome out_;
  std::chrono::steady_clock::time_point last_commit_;
  double output_seconds_ = 0;      // series rows and snapshots, this process
  double diagnostics_seconds_ = 0; // diagnostic samples, this process
  TimeSplit session_split_;        // this process's, as of the last account
  volatile std::sig_atomic_t no_stop_ = 0;
  const volatile std::sig_atomic_t* stop_; // a signal number once asked to stop (RunControl)
};

/// dV_L/dt fitted over the last `window` time units of the series, with the slope's ordinary
/// least-squares standard error (the samples are correlated, so it is a lower bound).
struct Trend {
  double slope = kNaN, stderr_ = kNaN;
};
Trend velocity_trend(const std::vector<SeriesRow>& rows, double window);

/// Steps of an interval, at least 1; 0 when the interval is 0 (never).
std::uint64_t steps_of(double interval, double dt);

/// run.progress_interval of the scene's text, 30 s when it has none.
double progress_interval_from(const Scene& s);

/// Replaces `path` by a new HDF5 file that `write` fills (given the file and its temporary
/// name), so that `path` is at any moment (SIGKILL included) the old or the new file, whole.
void write_atomically(const std::string& path,
                      const std::function<void(const h5::Handle&, const std::string&)>& write);

} // namespace chute::dem::driver
