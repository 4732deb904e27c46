// A recorded run of another engine (ReplaySource, chute/dem/run_session.hpp) taken through the
// driver's own schedule: each frame the schedule names is loaded as the engine state and then
// measured, sampled and snapshotted by the code that does so after a chute step, so the series,
// the steady-state decision, the fields and the summary of an imported run mean what a chute
// run's mean. Nothing is stepped: the contacts' springs and forces are the other engine's.
#include <algorithm>
#include <iostream>

#include "chute/common/error.hpp"
#include "chute/common/provenance.hpp"
#include "chute/common/version.hpp"
#include "run_driver.hpp"

namespace chute::dem::driver {

namespace {
/// Snapshots held before they are written out (each commit rewrites the file).
constexpr std::size_t kReplaySnapshotsHeld = 16;
} // namespace

std::uint64_t Driver::next_scheduled(std::uint64_t after) const {
  std::uint64_t next = std::max<std::uint64_t>(ds_.end_step, after + 1);
  next = std::min(next, (after / n_series_ + 1) * n_series_);
  if (n_snap_) next = std::min(next, (after / n_snap_ + 1) * n_snap_);
  if (ds_.average_start >= 0) {
    const auto a = static_cast<std::uint64_t>(ds_.average_start);
    next =
        std::min(next, after < a ? a + n_sample_ : a + ((after - a) / n_sample_ + 1) * n_sample_);
  }
  return next;
}

RunOutcome Driver::replay() {
  ReplaySource& src = *opt_.replay;
  if (!opt_.resume.empty())
    throw InputError("a replayed run (" + src.engine() + ") cannot be resumed; import it again");
  ReplayFrame f;
  if (!src.next(f)) throw InputError(src.engine() + ": the recorded run holds no frame");
  if (f.step != 0)
    throw InputError(src.engine() + ": the first frame is step " + std::to_string(f.step) +
                     "; the initial state (step 0) is needed");
  setup_fresh(&f.grains);
  if (scene_->mode != "duration")
    throw InputError("run.mode = \"" + scene_->mode +
                     "\": a replay has a fixed end; allowed: \"duration\"");
  ds_.sessions += session_start_ + ", " + kGitVersion + ", " + host_name() + " (import of " +
                  src.engine() + ")\n";
  const std::size_t N = sim_->particles().size();
  if (!opt_.quiet)
    std::cerr << "chute dem import: " << src.engine() << ", " << scene_->origin << ", N = " << N
              << ", " << ds_.end_step << " steps of dt = " << contacts_.dt << " -> " << path_
              << "\n";
  out_.path = path_;
  std::uint64_t last = 0;
  while (src.next(f)) {
    const std::uint64_t k = f.step;
    if (k <= last)
      throw InputError(src.engine() + ": frame of step " + std::to_string(k) + " after step " +
                       std::to_string(last) + "; frames must come in increasing step order");
    const std::uint64_t due = next_scheduled(last);
    if (k > due)
      throw InputError(src.engine() + ": no frame at step " + std::to_string(due) +
                       " (the scene's schedule measures there); the next is step " +
                       std::to_string(k));
    last = k;
    if (k != due) continue; // a step the schedule does not measure
    if (f.grains.size() != N)
      throw InputError(src.engine() + ": step " + std::to_string(k) + " has " +
                       std::to_string(f.grains.size()) + " grains, step 0 had " +
                       std::to_string(N) + " (grains lost)");
    EngineState st;
    st.step = k;
    st.time = sim_->time_at(k);
    st.particles = std::move(f.grains);
    sim_->load_state(std::move(st));
    if (k % n_series_ == 0) {
      series_.push_back(measure(f.tally));
      on_series(k);
    }
    if (averaging_at(k)) {
      diag_->sample(*sim_, f.tally, f.has_records ? &f.records : nullptr);
      ds_.vl_samples.push_back(sim_->mean_velocity_x());
    }
    if ((n_snap_ && k % n_snap_ == 0) || k == ds_.end_step) pending_.push_back(snapshot());
    if (k == ds_.end_step) break;
    // Snapshots go to the file as they come (memory: a few frames, whatever the run's length).
    if (pending_.size() >= kReplaySnapshotsHeld) commit("running", false);
  }
  if (last != ds_.end_step)
    throw InputError(src.engine() + ": the recorded run ends at step " + std::to_string(last) +
                     ", the scene's at step " + std::to_string(ds_.end_step) +
                     " (run.duration / dt); did the engine stop early?");
  ds_.wall_seconds = src.wall_seconds();
  out_.state = ds_.steady ? "steady" : "finished";
  commit(out_.state, true);
  out_.steady = ds_.steady;
  out_.steady_since = ds_.steady_since;
  out_.time = sim_->time();
  out_.step = sim_->step_count();
  out_.wall_seconds = ds_.wall_seconds;
  return out_;
}

} // namespace chute::dem::driver
