// The schedule of `chute dem run`: a fresh run's setup, and the step loop that measures,
// snapshots, checks, checkpoints and stops on the steps the schedule names.
//
// Scheduling is in integer steps (series every round(series_interval/dt) steps, and so on), so
// an interrupted and resumed run takes its measurements on exactly the same steps as one that
// never stopped; measuring a step (StepTally) changes no force, so the trajectories are equal
// bit for bit, on any number of threads (the force loop sums every force in one fixed order).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <iostream>

#include "chute/common/error.hpp"
#include "chute/common/provenance.hpp"
#include "chute/common/version.hpp"
#include "chute/dem/run_progress.hpp"
#include "run_driver.hpp"

namespace chute::dem {
namespace driver {
namespace {

/// Steps between overlap checks outside series/sample steps (a measuring step costs more).
constexpr std::uint64_t kOverlapCheckEvery = 64;
/// Steps between the per-grain tripwire checks: one pass over x, v, w costs ~10 % of a serial
/// step at N = 15584, so every 8th step (~1 %); a blown-up grain stays NaN, fast or behind a
/// wall for far longer than 8 steps.
constexpr std::uint64_t kGrainCheckEvery = 8;
/// Steps between clock reads (progress, wall-clock checkpoints).
constexpr std::uint64_t kClockEvery = 32;

} // namespace

namespace fs = std::filesystem;

std::uint64_t steps_of(double interval, double dt) {
  return interval > 0
             ? std::max<std::uint64_t>(1, static_cast<std::uint64_t>(std::llround(interval / dt)))
             : 0;
}

double Driver::target_time() const {
  if (scene_->mode == "until_steady" && ds_.average_start < 0) return scene_->max_duration;
  return static_cast<double>(ds_.end_step) * contacts_.dt;
}

void Driver::schedule() {
  const Scene& s = *scene_;
  const double dt = contacts_.dt;
  n_series_ = steps_of(s.series_interval, dt);
  n_snap_ = steps_of(s.snapshot_interval, dt);
  n_sample_ = steps_of(s.sample_interval, dt);
  n_ckpt_ = steps_of(s.checkpoint_interval, dt);
  avg_steps_ = steps_of(s.average_window, dt);
  crit_.window = s.steady_window;
  crit_.tolerance = s.steady_tolerance;
  if (s.mode == "until_steady")
    cap_step_ = static_cast<std::uint64_t>(std::llround(s.max_duration / dt));
}

void Driver::setup_fresh(Particles* given) {
  std::vector<std::string> sets = opt_.overrides;
  if (opt_.threads > 0) sets.push_back("run.threads=" + std::to_string(opt_.threads));
  scene_ = opt_.scene_path.empty() ? default_scene(sets) : load_scene_file(opt_.scene_path, sets);
  path_ = opt_.output;
  if (path_.empty()) {
    const std::string stem =
        opt_.scene_path.empty() ? "chute_run" : fs::path(opt_.scene_path).stem().string();
    path_ = stem + ".h5";
  }
  if (fs::exists(path_) && !ctl_.overwrite)
    throw InputError("output file '" + path_ + "' exists; continue it with --resume " + path_ +
                     ", or replace it with --overwrite");
  contacts_ = derive_contacts(*scene_);
  if (given) {
    sim_ = std::make_unique<Simulation>(*scene_, contacts_, std::move(*given));
  } else if (scene_->run_file.empty()) {
    sim_ = std::make_unique<Simulation>(*scene_, contacts_, initial_particles(*scene_));
  } else {
    ContinuationSource src;
    EngineState st = load_continuation(*scene_, contacts_.dt, src);
    Particles grains = st.particles;
    sim_ = std::make_unique<Simulation>(*scene_, contacts_, std::move(grains));
    sim_->load_state(std::move(st));
    cont_ = std::move(src);
  }
  diag_ = std::make_unique<Diagnostics>(*scene_);
  schedule();
  const Scene& s = *scene_;
  const double dt = contacts_.dt;
  if (s.mode == "until_steady") {
    ds_.end_step = cap_step_;
  } else {
    ds_.end_step = static_cast<std::uint64_t>(std::llround(s.duration / dt));
    ds_.average_start =
        static_cast<std::int64_t>(ds_.end_step > avg_steps_ ? ds_.end_step - avg_steps_ : 0);
  }
  ds_.first_start = session_start_;
  ds_.first_command = command_line();
  ds_.first_host = host_name();
}

RunOutcome Driver::run() {
  session_start_ = utc_now_iso();
  if (opt_.replay) return replay();
  if (opt_.resume.empty())
    setup_fresh();
  else
    setup_resume();
  ds_.sessions += session_start_ + ", " + kGitVersion + ", " + host_name() + "\n";
  const Scene& s = *scene_;
  const double dt = contacts_.dt;
  const std::size_t N = sim_->particles().size();
  Progress progress(opt_.quiet, ctl_.progress_interval_s >= 0 ? ctl_.progress_interval_s
                                                              : progress_interval_from(s));
  if (!opt_.quiet)
    std::cerr << "chute dem run: "
              << (opt_.resume.empty()
                      ? s.origin
                      : "resuming " + path_ + " at t = " + std::to_string(sim_->time()))
              << ", N = " << N << ", theta = " << s.angle_deg() << " deg, dt = " << dt << ", mode "
              << s.mode << ", force loop " << sim_->force_loop_name() << " -> " << path_ << "\n";
  if (ctl_.on_start) ctl_.on_start();
  out_.path = path_;
  const std::uint64_t start_step = sim_->step_count();
  const std::uint64_t rebuilds0 = sim_->neighbour_list().rebuild_count;
  const std::uint64_t wide0 = sim_->neighbour_list().wide.build_count;
  const std::uint64_t near0 = sim_->near_list_builds();
  if (opt_.resume.empty()) commit("running", false); // the file exists from the start
  {
    const Trip t0 = check_grains(*sim_);
    if (t0.tripped) trip(t0);
  }
  last_commit_ = std::chrono::steady_clock::now();
  const auto loop_start = std::chrono::steady_clock::now();
  auto wall_now = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - loop_start).count();
  };
  StepTally tally;
  std::vector<ContactRecord> records;
  const bool want_records = diag_->needs_records();
  const double wall_before = ds_.wall_seconds;
  const TimeSplit split_before = ds_.split;
  double loop_writes = 0; // checkpoints written inside the loop
  // This session's split of its wall time so far (the loop's, and every file write), added to
  // the earlier sessions' for the provenance.
  auto account = [&](double loop_wall) {
    session_split_.diagnostics = diagnostics_seconds_;
    session_split_.output = output_seconds_ + out_.checkpoint_seconds;
    session_split_.stepping = loop_wall - diagnostics_seconds_ - output_seconds_ - loop_writes;
    ds_.split.diagnostics = split_before.diagnostics + session_split_.diagnostics;
    ds_.split.output = split_before.output + session_split_.output;
    ds_.split.stepping = split_before.stepping + session_split_.stepping;
  };
  auto commit_in_loop = [&] {
    const double before = out_.checkpoint_seconds;
    commit("running", false);
    loop_writes += out_.checkpoint_seconds - before;
  };
  ProgressState ps;
  while (sim_->step_count() < ds_.end_step) {
    const std::uint64_t k = sim_->step_count() + 1;
    // until_steady without a steady state: average the last window before the cap anyway.
    if (s.mode == "until_steady" && ds_.average_start < 0 && k + avg_steps_ >= cap_step_ + 1) {
      ds_.average_start = static_cast<std::int64_t>(k - 1);
      // Always a full window, also when a resume lowered the cap below the current time.
      ds_.end_step = std::max<std::uint64_t>(cap_step_, k - 1 + avg_steps_);
      ds_.fallback_average = true;
    }
    const bool series = k % n_series_ == 0;
    const bool sample = averaging_at(k);
    const bool measure_step = series || sample || k % kOverlapCheckEvery == 0;
    if (measure_step) tally = StepTally{};
    records.clear();
    // When nothing below looks at the grains after step k, the step leaves step k + 1 open
    // (Simulation::step): one pass over the grains fewer, the same bits. A signal that comes
    // meanwhile stops the run one step later, at a whole step.
    const bool grain_check = k % kGrainCheckEvery == 0 || k == ds_.end_step;
    const bool snapshot_step = n_snap_ && k % n_snap_ == 0;
    const bool checkpoint_step = n_ckpt_ && k % n_ckpt_ == 0;
    const bool clock_step = k % kClockEvery == 0;
    const bool watched = measure_step || ctl_.after_step || grain_check || snapshot_step ||
                         checkpoint_step || clock_step || *stop_ != 0 ||
                         (ctl_.stop_after_time >= 0 && sim_->time_at(k) >= ctl_.stop_after_time);
    sim_->step(measure_step ? &tally : nullptr, sample && want_records ? &records : nullptr,
               !watched);
    if (ctl_.after_step) ctl_.after_step(*sim_, k);
    if (grain_check) {
      const Trip t = check_grains(*sim_);
      if (t.tripped) trip(t);
    }
    // A continuation's first steps still carry the source's overlaps (a tripped state).
    const bool grace =
        cont_ && k <= static_cast<std::uint64_t>(std::max(0LL, cont_->overlap_grace_steps));
    if (measure_step && !grace) {
      const Trip t = check_overlap(*sim_, tally);
      if (t.tripped) trip(t);
    }
    if (series || sample || snapshot_step) {
      const auto o0 = std::chrono::steady_clock::now();
      if (series) {
        series_.push_back(measure(tally));
        on_series(k);
      }
      double in_diag = 0;
      if (sample) {
        const auto d0 = std::chrono::steady_clock::now();
        diag_->sample(*sim_, tally, want_records ? &records : nullptr);
        ds_.vl_samples.push_back(sim_->mean_velocity_x());
        in_diag = std::chrono::duration<double>(std::chrono::steady_clock::now() - d0).count();
        diagnostics_seconds_ += in_diag;
        ++out_.diagnostic_samples;
      }
      if (snapshot_step) pending_.push_back(snapshot());
      output_seconds_ +=
          std::chrono::duration<double>(std::chrono::steady_clock::now() - o0).count() - in_diag;
    }
    if (k == ds_.end_step && refuse_drifting_average(k) && !opt_.quiet)
      std::cerr << "\nchute dem run: the average since t = " << ds_.rejected_steady.back()
                << " drifted (V_L); the steady state is refused, the run goes on\n";
    const bool stop_now = (*stop_ != 0 && !sim_->open()) ||
                          (ctl_.stop_after_time >= 0 && sim_->time() >= ctl_.stop_after_time);
    bool checkpoint = checkpoint_step && k < ds_.end_step;
    if (clock_step || stop_now) {
      const auto now = std::chrono::steady_clock::now();
      if (s.checkpoint_wall_seconds > 0 &&
          std::chrono::duration<double>(now - last_commit_).count() >= s.checkpoint_wall_seconds)
        checkpoint = true;
      ps.time = sim_->time();
      ps.target = target_time();
      ps.particle_steps = (k - start_step) * N;
      ps.v_l = series_.empty() ? sim_->mean_velocity_x() : series_.back().v_l;
      ps.steady = ds_.steady;
      ps.averaging = ds_.average_start >= 0 && k > static_cast<std::uint64_t>(ds_.average_start);
      progress.update(ps);
    }
    if (stop_now) {
      out_.interrupted_by = *stop_ != 0 ? int(*stop_) : -1;
      ds_.wall_seconds = wall_before + wall_now();
      account(wall_now());
      commit_in_loop();
      progress.finish();
      out_.state = "running";
      break;
    }
    if (checkpoint && k < ds_.end_step) {
      ds_.wall_seconds = wall_before + wall_now();
      account(wall_now());
      commit_in_loop();
    }
  }
  out_.wall_seconds = wall_now();
  account(out_.wall_seconds);
  if (!out_.interrupted_by) {
    if (committed_snaps_.empty() || committed_snaps_.back().first != sim_->step_count())
      if (pending_.empty() || pending_.back().step != sim_->step_count())
        pending_.push_back(snapshot());
    ds_.wall_seconds = wall_before + out_.wall_seconds;
    out_.state = ds_.steady ? "steady" : "finished";
    commit(out_.state, true);
    ps.time = sim_->time();
    ps.target = target_time();
    ps.particle_steps = (sim_->step_count() - start_step) * N;
    progress.update(ps, true);
    progress.finish();
  }
  out_.steady = ds_.steady;
  out_.steady_since = ds_.steady_since;
  out_.time = sim_->time();
  out_.step = sim_->step_count();
  out_.stepping_seconds = session_split_.stepping;
  out_.diagnostics_seconds = session_split_.diagnostics;
  out_.output_seconds = output_seconds_ + out_.checkpoint_seconds; // the final write too
  out_.list_rebuilds = sim_->neighbour_list().rebuild_count - rebuilds0;
  out_.wide_list_builds = sim_->neighbour_list().wide.build_count - wide0;
  out_.near_list_builds = sim_->near_list_builds() - near0;
  return out_;
}

} // namespace driver

RunOutcome run_scene(const RunOptions& options, const RunControl& control) {
  driver::Driver d(options, control);
  return d.run();
}

} // namespace chute::dem
