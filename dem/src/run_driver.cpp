// The production run (`chute dem run`): schedule, output, checkpoints, steady state, progress,
// tripwires. Layout of the run file in docs/runs.md ("Run file layout"); the contract of the
// library call in chute/dem/run_session.hpp.
//
// Scheduling is in integer steps (series every round(series_interval/dt) steps, and so on), so
// an interrupted and resumed run takes its measurements on exactly the same steps as one that
// never stopped; measuring a step (StepTally) changes no force, so the trajectories are equal
// bit for bit, on any number of threads (the force loop sums every force in one fixed order).
#include "chute/dem/run_session.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <limits>
#include <numeric>
#include <optional>
#include <sstream>
#include <toml++/toml.h>

#include "chute/common/error.hpp"
#include "chute/common/provenance.hpp"
#include "chute/common/version.hpp"
#include "chute/dem/diagnostics/diagnostics.hpp"
#include "chute/dem/io/checkpoint.hpp"
#include "chute/dem/io/h5.hpp"
#include "chute/dem/run_continuation.hpp"
#include "chute/dem/run_progress.hpp"
#include "chute/dem/run_steady.hpp"
#include "chute/dem/run_tripwire.hpp"
#include "chute/dem/statistics.hpp"
#include "chute/dem/units.hpp"
#include "chute/runfile/summary.hpp"

namespace chute::dem {
namespace {

namespace fs = std::filesystem;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
/// Steps between overlap checks outside series/sample steps (a measuring step costs more).
constexpr std::uint64_t kOverlapCheckEvery = 64;
/// Steps between the per-grain tripwire checks: one pass over x, v, w costs ~10 % of a serial
/// step at N = 15584, so every 8th step (~1 %); a blown-up grain stays NaN, fast or behind a
/// wall for far longer than 8 steps.
constexpr std::uint64_t kGrainCheckEvery = 8;
/// Steps between clock reads (progress, wall-clock checkpoints).
constexpr std::uint64_t kClockEvery = 32;

std::string signal_name(int s) {
  return s == SIGINT    ? "SIGINT"
         : s == SIGTERM ? "SIGTERM"
         : s < 0        ? "--stop-after"
                        : "signal " + std::to_string(s);
}

struct SeriesRow {
  std::uint64_t step = 0;
  double time = 0, v_l = 0, ek_trans = 0, ek_rot = 0, elastic = 0;
  std::int64_t pair_contacts = 0, wall_contacts = 0;
  std::array<Vec3, 3> force{};
  double mean_height = 0, max_overlap = 0;
};

struct Snapshot {
  std::uint64_t step = 0;
  double time = 0;
  std::vector<Vec3> x, v, w;
  std::vector<std::int32_t> image; // N x 3 (img_x, img_y, 0)
  std::vector<std::int64_t> id;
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
  long long resumes = 0;
  std::string first_start, first_command, first_host;
  /// One line per session that stepped this file: "start time, code version, host".
  std::string sessions;
};

const char* const kObservables[] = {"V_L",
                                    "kinetic_energy_translational",
                                    "kinetic_energy_rotational",
                                    "kinetic_energy",
                                    "elastic_energy",
                                    "pair_contacts",
                                    "wall_contacts",
                                    "contacts",
                                    "mean_height",
                                    "max_overlap"};

double progress_interval_from(const Scene& s) {
  try {
    auto t = toml::parse(s.toml_text);
    if (auto v = t.at_path("run.progress_interval").value<double>()) return *v;
  } catch (const toml::parse_error&) {
  }
  return 30.0;
}

void fsync_path(const std::string& path, bool directory) {
  const int fd = ::open(path.c_str(), directory ? O_RDONLY | O_DIRECTORY : O_RDONLY);
  if (fd < 0) return;
  ::fsync(fd);
  ::close(fd);
}

std::uint64_t steps_of(double interval, double dt) {
  return interval > 0
             ? std::max<std::uint64_t>(1, static_cast<std::uint64_t>(std::llround(interval / dt)))
             : 0;
}

class Driver {
public:
  Driver(const RunOptions& o, const RunControl& c)
      : opt_(o), ctl_(c), stop_(c.stop_request ? c.stop_request : &no_stop_) {}
  RunOutcome run();

private:
  void setup_fresh();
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
  void write_xdmf() const;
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
  double output_seconds_ = 0;
  volatile std::sig_atomic_t no_stop_ = 0;
  const volatile std::sig_atomic_t* stop_; // a signal number once asked to stop (RunControl)
};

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

void Driver::setup_fresh() {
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
  if (scene_->run_file.empty()) {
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

void Driver::read_series(hid_t f) {
  series_.clear();
  if (!h5::exists(f, "observables/V_L/value")) return;
  auto steps = h5::read<std::uint64_t>(f, "observables/V_L/step");
  auto col = [&](const char* name) {
    return h5::read<double>(f, std::string("observables/") + name + "/value");
  };
  auto icol = [&](const char* name) {
    return h5::read<std::int64_t>(f, std::string("observables/") + name + "/value");
  };
  const auto time = h5::read<double>(f, "observables/V_L/time");
  const auto vl = col("V_L"), et = col("kinetic_energy_translational"),
             er = col("kinetic_energy_rotational");
  const auto el = col("elastic_energy"), mh = col("mean_height"), mo = col("max_overlap");
  const auto pc = icol("pair_contacts"), wc = icol("wall_contacts");
  const auto fb = col("force_base");
  std::vector<double> fl, fh;
  if (h5::exists(f, "observables/force_wall_low/value")) {
    fl = col("force_wall_low");
    fh = col("force_wall_high");
  }
  const std::size_t n = steps.size();
  if (time.size() != n || vl.size() != n || et.size() != n || er.size() != n || el.size() != n ||
      mh.size() != n || mo.size() != n || pc.size() != n || wc.size() != n || fb.size() != 3 * n ||
      (!fl.empty() && (fl.size() != 3 * n || fh.size() != 3 * n)))
    throw InputError("'" + path_ +
                     "': the /observables series have unequal lengths (damaged file)");
  series_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    SeriesRow& r = series_[i];
    r.step = steps[i], r.time = time[i], r.v_l = vl[i], r.ek_trans = et[i], r.ek_rot = er[i];
    r.elastic = el[i], r.mean_height = mh[i], r.max_overlap = mo[i];
    r.pair_contacts = pc[i], r.wall_contacts = wc[i];
    r.force[0] = {fb[3 * i], fb[3 * i + 1], fb[3 * i + 2]};
    if (!fl.empty()) {
      r.force[1] = {fl[3 * i], fl[3 * i + 1], fl[3 * i + 2]};
      r.force[2] = {fh[3 * i], fh[3 * i + 1], fh[3 * i + 2]};
    }
  }
}

/// Keys a resume may change: run limits and bookkeeping, never the physics or the measurement
/// schedule (those must stay what the file's first steps were taken with).
const std::vector<std::string>& resumable_keys() {
  static const std::vector<std::string> keys = {"run.max_duration", "run.average_window",
                                                "run.threads", "run.progress_interval",
                                                "run.checkpoint_wall_seconds"};
  return keys;
}

void check_resume_overrides(const std::vector<std::string>& overrides) {
  const auto& keys = resumable_keys();
  for (const auto& o : overrides) {
    const std::string key = o.substr(0, o.find('='));
    if (std::find(keys.begin(), keys.end(), key) != keys.end()) continue;
    std::string allowed;
    for (const auto& k : keys) allowed += (allowed.empty() ? "" : ", ") + k;
    throw InputError("--set " + o + " with --resume: '" + key +
                     "' cannot change on a resume (the physics and the measurement schedule "
                     "come from the run file); keys a resume may set: " +
                     allowed);
  }
}

void Driver::setup_resume() {
  if (!opt_.scene_path.empty())
    throw InputError("--resume takes the scene from the run file; drop the scene file");
  check_resume_overrides(opt_.overrides);
  path_ = opt_.resume;
  if (!opt_.output.empty() && fs::path(opt_.output) != fs::path(path_))
    throw InputError("--resume " + path_ + " continues that file; -o " + opt_.output +
                     " must be the same or absent");
  const runfile::RunSummary prev =
      runfile::read_run_summary(path_); // clear errors for foreign files
  if (prev.state != "running")
    throw InputError("'" + path_ + "' is " + prev.state +
                     "; only a running (interrupted) run can be resumed");
  std::remove((path_ + ".tmp").c_str()); // a commit killed half-way
  h5::Quiet quiet;
  h5::Handle f = h5::open_file(path_, false);
  h5::Handle sg = h5::open_group(f.id(), "scene");
  std::string origin = "<run file>";
  h5::read_attr(sg.id(), "origin", origin);
  // The stored scene text is the validated one, so run limits set now are re-validated and
  // end up in the file's /scene (the command line that set them in /provenance).
  scene_ = parse_scene(h5::read_text(sg.id(), "toml"), origin, opt_.overrides);
  if (opt_.threads > 0) scene_->threads = opt_.threads;
  contacts_ = derive_contacts(*scene_);
  {
    h5::Handle pg = h5::open_group(f.id(), "parameters");
    double dt = 0;
    if (!h5::read_attr(pg.id(), "dt", dt) || dt != contacts_.dt)
      throw InputError("'" + path_ + "': the time step derived now (" +
                       std::to_string(contacts_.dt) +
                       ") differs from the file's; it was written by another chute version");
  }
  h5::Handle cg = h5::open_group(f.id(), "checkpoint");
  EngineState st = io::load_engine_state(cg.id());
  Particles initial = st.particles;
  sim_ = std::make_unique<Simulation>(*scene_, contacts_, std::move(initial));
  sim_->load_state(std::move(st));
  diag_ = std::make_unique<Diagnostics>(*scene_);
  h5::Handle dg = h5::open_group(cg.id(), "driver");
  long long v = 0;
  h5::read_attr(dg.id(), "steady", v);
  ds_.steady = v != 0;
  h5::read_attr(dg.id(), "steady_since", ds_.steady_since);
  if (!h5::read_attr(dg.id(), "average_start", v))
    throw InputError("'" + path_ + "': damaged checkpoint (no average_start)");
  ds_.average_start = v;
  if (!h5::read_attr(dg.id(), "end_step", v))
    throw InputError("'" + path_ + "': damaged checkpoint (no end_step)");
  ds_.end_step = static_cast<std::uint64_t>(v);
  h5::read_attr(dg.id(), "fallback_average", v);
  ds_.fallback_average = v != 0;
  h5::read_attr(dg.id(), "wall_seconds", ds_.wall_seconds);
  h5::read_attr(dg.id(), "resumes", ds_.resumes);
  ++ds_.resumes;
  ds_.vl_samples = h5::read<double>(dg.id(), "vl_samples");
  if (h5::exists(dg.id(), "rejected_steady"))
    ds_.rejected_steady = h5::read<double>(dg.id(), "rejected_steady");
  if (h5::exists(cg.id(), "diagnostics")) {
    h5::Handle dd = h5::open_group(cg.id(), "diagnostics");
    diag_->load(dd.id());
  }
  h5::Handle pv = h5::open_group(f.id(), "provenance");
  h5::read_attr(pv.id(), "start_time", ds_.first_start);
  h5::read_attr(pv.id(), "command_line", ds_.first_command);
  h5::read_attr(pv.id(), "host", ds_.first_host);
  if (!h5::read_attr(pv.id(), "sessions", ds_.sessions)) { // files of chute before sessions
    std::string v;
    h5::read_attr(pv.id(), "code_version", v);
    ds_.sessions = ds_.first_start + ", " + v + ", " + ds_.first_host + "\n";
  }
  cont_ = read_continuation(f.id());
  read_series(f.id());
  if (h5::exists(f.id(), "particles/all/position/step")) {
    auto st2 = h5::read<std::uint64_t>(f.id(), "particles/all/position/step");
    auto tt = h5::read<double>(f.id(), "particles/all/position/time");
    for (std::size_t i = 0; i < st2.size() && i < tt.size(); ++i)
      committed_snaps_.push_back({st2[i], tt[i]});
  }
  if (ds_.average_start >= 0 &&
      std::find_if(opt_.overrides.begin(), opt_.overrides.end(), [](const std::string& o) {
        return o.rfind("run.average_window=", 0) == 0;
      }) != opt_.overrides.end())
    throw InputError("--set run.average_window with --resume: '" + path_ +
                     "' is already averaging; the window can only change before it opens");
  schedule();
  // A new run.max_duration moves the cap of a run still waiting for its steady state.
  // A cap already passed still gets its full fallback window (the loop opens it on the next
  // step), so a run can be wound up "now" without losing the average.
  if (scene_->mode == "until_steady" && ds_.average_start < 0)
    ds_.end_step = std::max<std::uint64_t>(cap_step_, sim_->step_count() + 1);
  have_file_ = true;
}

SeriesRow Driver::measure(const StepTally& t) const {
  SeriesRow r;
  r.step = sim_->step_count();
  r.time = sim_->time();
  r.v_l = sim_->mean_velocity_x();
  r.ek_trans = sim_->kinetic_translational();
  r.ek_rot = sim_->kinetic_rotational();
  r.elastic = t.elastic_energy;
  r.pair_contacts = static_cast<std::int64_t>(t.pair_contacts);
  r.wall_contacts = static_cast<std::int64_t>(t.wall_contacts);
  r.force = t.wall_force;
  r.max_overlap = t.max_overlap;
  const Particles& p = sim_->particles();
  double z = 0;
  for (std::size_t i = 0; i < p.size(); ++i) z += p.x[i].z;
  r.mean_height = p.size() ? z / static_cast<double>(p.size()) : 0.0;
  return r;
}

Snapshot Driver::snapshot() const {
  const Particles& p = sim_->particles();
  Snapshot s;
  s.step = sim_->step_count();
  s.time = sim_->time();
  // Rows in id order: the engine renumbers grains by position (spatial_order.hpp), and a row
  // should be the same grain in every snapshot (ParaView and h5py users index by row).
  std::vector<std::size_t> order(p.size());
  std::iota(order.begin(), order.end(), std::size_t(0));
  std::sort(order.begin(), order.end(),
            [&](std::size_t a, std::size_t b) { return p.id[a] < p.id[b]; });
  const std::size_t n = p.size();
  s.x.resize(n), s.v.resize(n), s.w.resize(n), s.id.resize(n);
  s.image.assign(3 * n, 0);
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t i = order[k];
    s.x[k] = p.x[i], s.v[k] = p.v[i], s.w[k] = p.w[i], s.id[k] = p.id[i];
    s.image[3 * k] = p.img_x[i], s.image[3 * k + 1] = p.img_y[i];
  }
  return s;
}

void Driver::on_series(std::uint64_t k) {
  if (ds_.steady) return;
  const std::size_t n = series_.size();
  std::vector<double> t(n), v(n), e(n);
  const double N = static_cast<double>(sim_->particles().size());
  for (std::size_t i = 0; i < n; ++i) {
    t[i] = series_[i].time;
    v[i] = series_[i].v_l;
    e[i] = (series_[i].ek_trans + series_[i].ek_rot) / N;
  }
  // Only the last window matters: trim the copy for long runs.
  if (!steady_test(t, v, e, crit_).steady) return;
  ds_.steady = true;
  ds_.steady_since = series_.back().time;
  if (scene_->mode == "until_steady" && ds_.average_start < 0) {
    ds_.average_start = static_cast<std::int64_t>(k);
    ds_.end_step = k + avg_steps_;
  }
}

/// dV_L/dt fitted over the last `window` time units of the series, with the slope's ordinary
/// least-squares standard error (the samples are correlated, so it is a lower bound).
struct Trend {
  double slope = kNaN, stderr_ = kNaN;
};
Trend velocity_trend(const std::vector<SeriesRow>& rows, double window) {
  Trend tr;
  if (rows.size() < 3) return tr;
  const double t_end = rows.back().time;
  double n = 0, st = 0, sv = 0;
  for (const auto& r : rows)
    if (r.time >= t_end - window) n += 1, st += r.time, sv += r.v_l;
  if (n < 3) return tr;
  const double tm = st / n, vm = sv / n;
  double stt = 0, stv = 0;
  for (const auto& r : rows)
    if (r.time >= t_end - window)
      stt += (r.time - tm) * (r.time - tm), stv += (r.time - tm) * (r.v_l - vm);
  if (!(stt > 0)) return tr;
  tr.slope = stv / stt;
  double ss = 0;
  for (const auto& r : rows)
    if (r.time >= t_end - window) {
      const double e = r.v_l - vm - tr.slope * (r.time - tm);
      ss += e * e;
    }
  tr.stderr_ = std::sqrt(ss / (n - 2) / stt);
  return tr;
}

bool Driver::refuse_drifting_average(std::uint64_t k) {
  const Scene& s = *scene_;
  if (s.mode != "until_steady" || !ds_.steady || ds_.fallback_average || ds_.average_start < 0)
    return false;
  const double t0 = sim_->time_at(static_cast<std::uint64_t>(ds_.average_start));
  std::vector<double> t, v;
  for (const auto& r : series_)
    if (r.time > t0) t.push_back(r.time), v.push_back(r.v_l);
  if (!window_drifts(t, v, crit_)) return false;
  ds_.rejected_steady.push_back(ds_.steady_since);
  ds_.steady = false;
  ds_.steady_since = kNaN;
  ds_.average_start = -1;
  ds_.vl_samples.clear();
  diag_ = std::make_unique<Diagnostics>(s); // the window's samples are no steady average
  ds_.end_step = std::max<std::uint64_t>(cap_step_, k + 1);
  return true;
}

runfile::RunSummary Driver::make_summary(const std::string& state, bool final) const {
  const Scene& s = *scene_;
  runfile::RunSummary r;
  r.state = state;
  r.steady = ds_.steady;
  r.steady_since = ds_.steady ? ds_.steady_since : kNaN;
  r.regime = "not steady";
  r.duration = sim_->time();
  r.holdup = s.holdup;
  r.angle_deg = s.angle_deg();
  r.length = s.length;
  r.width = s.periodic_y ? kNaN : s.width;
  r.grain_friction = s.grain.friction;
  r.wall_friction = s.wall.friction;
  r.stiffness = s.stiffness;
  if (!ds_.vl_samples.empty()) {
    const MeanError m = block_average(ds_.vl_samples);
    r.scalars["V_L"] = {m.mean, m.stderr_};
  } else {
    r.scalars["V_L"] = {sim_->mean_velocity_x(), kNaN};
  }
  if (final) diag_->finalize(*sim_, r);
  if (!ds_.steady) {
    r.regime = "not steady"; // the mark every downstream reader sees
    // How far from steady: dV_L/dt over the detector's last window (least squares).
    const Trend a = velocity_trend(series_, s.steady_window);
    if (std::isfinite(a.slope)) r.scalars["final_acceleration"] = {a.slope, a.stderr_};
  }
  return r;
}

void Driver::write_static(hid_t f) const {
  const Scene& s = *scene_;
  h5::attr(f, "chute_format", runfile::kFormatName);
  h5::attr(f, "chute_format_version", runfile::kFormatVersion);
  {
    h5::Handle g = h5::create_group(f, "h5md");
    h5::attr(g.id(), "version", std::vector<double>{1, 1});
    h5::Handle a = h5::create_group(g.id(), "author");
    h5::attr(a.id(), "name", host_name());
    h5::Handle c = h5::create_group(g.id(), "creator");
    h5::attr(c.id(), "name", "chute");
    h5::attr(c.id(), "version", std::string(kVersion) + " (" + kGitVersion + ")");
  }
  {
    h5::Handle g = h5::create_group(f, "scene");
    h5::write_text(g.id(), "toml", s.toml_text);
    h5::attr(g.id(), "origin", s.origin);
    h5::attr(g.id(), "grains", static_cast<long long>(sim_->particles().size()));
    h5::attr(g.id(), "length", s.length);
    h5::attr(g.id(), "width", s.width);
    h5::attr(g.id(), "periodic_y", s.periodic_y);
    h5::attr(g.id(), "holdup", s.holdup);
    h5::attr(g.id(), "angle_deg", s.angle_deg());
    h5::attr(g.id(), "grain_restitution", s.grain.restitution);
    h5::attr(g.id(), "grain_tangential_restitution", s.grain.tangential_restitution);
    h5::attr(g.id(), "grain_friction", s.grain.friction);
    h5::attr(g.id(), "wall_restitution", s.wall.restitution);
    h5::attr(g.id(), "wall_tangential_restitution", s.wall.tangential_restitution);
    h5::attr(g.id(), "wall_friction", s.wall.friction);
    h5::attr(g.id(), "stiffness", s.stiffness);
    h5::attr(g.id(), "wall_stiffness", s.wall_stiffness.value_or(s.stiffness));
    h5::attr(g.id(), "steps_per_collision", s.steps_per_collision);
    h5::attr(g.id(), "skin", s.skin);
    h5::attr(g.id(), "mode", s.mode);
    h5::attr(g.id(), "duration", s.duration);
    h5::attr(g.id(), "max_duration", s.max_duration);
    h5::attr(g.id(), "average_window", s.average_window);
    h5::attr(g.id(), "steady_window", s.steady_window);
    h5::attr(g.id(), "steady_tolerance", s.steady_tolerance);
    h5::attr(g.id(), "seed", static_cast<long long>(s.seed));
    h5::attr(g.id(), "series_interval", s.series_interval);
    h5::attr(g.id(), "snapshot_interval", s.snapshot_interval);
    h5::attr(g.id(), "sample_interval", s.sample_interval);
    h5::attr(g.id(), "diagnostics", s.diagnostics);
    h5::attr(g.id(), "max_overlap", s.max_overlap);
    h5::attr(g.id(), "max_speed", s.max_speed);
  }
  {
    h5::Handle g = h5::create_group(f, "parameters");
    h5::attr(g.id(), "dt", contacts_.dt);
    h5::attr(g.id(), "dt_source", contacts_.dt_source);
    h5::attr(g.id(), "force_loop", sim_->force_loop_name());
    h5::attr(g.id(), "rotation", sim_->rotation_enabled());
    h5::attr(g.id(), "threads", sim_->threads());
    const std::pair<const char*, const ContactCoefficients*> types[] = {
        {"grain_grain", &contacts_.grain}, {"grain_wall", &contacts_.wall}};
    for (const auto& [name, c] : types) {
      h5::Handle t = h5::create_group(g.id(), name);
      h5::attr(t.id(), "kn", c->kn);
      h5::attr(t.id(), "gamma_n", c->gamma_n);
      h5::attr(t.id(), "kt", c->kt);
      h5::attr(t.id(), "gamma_t", c->gamma_t);
      h5::attr(t.id(), "mu", c->mu);
      h5::attr(t.id(), "m_eff", c->m_eff);
      h5::attr(t.id(), "t_c", c->t_c);
      h5::attr(t.id(), "e_target", c->e_target);
      h5::attr(t.id(), "beta_target", c->beta_target);
      h5::attr(t.id(), "e_measured", c->e_measured);
      h5::attr(t.id(), "beta_measured", c->beta_measured);
      h5::attr(t.id(), "normal_source", c->normal_source);
      h5::attr(t.id(), "tangential_source", c->tangential_source);
    }
  }
  {
    h5::Handle g = h5::create_group(f, "provenance");
    h5::attr(g.id(), "seed", static_cast<long long>(s.seed));
    h5::attr(g.id(), "code_version", kGitVersion);
    h5::attr(g.id(), "version", kVersion);
    h5::attr(g.id(), "command_line", ds_.first_command);
    h5::attr(g.id(), "host", ds_.first_host);
    h5::attr(g.id(), "start_time", ds_.first_start);
    h5::attr(g.id(), "end_time", utc_now_iso()); // time of this write (final: end of the run)
    h5::attr(g.id(), "last_command_line", command_line());
    h5::attr(g.id(), "last_host", host_name());
    h5::attr(g.id(), "last_start_time", session_start_);
    h5::attr(g.id(), "resumes", ds_.resumes);
    h5::attr(g.id(), "wall_seconds", ds_.wall_seconds);
    h5::attr(g.id(), "sessions", ds_.sessions);
  }
  if (cont_) write_continuation(f, *cont_);
}

void Driver::write_observables(hid_t f) const {
  const std::size_t n = series_.size();
  std::vector<std::uint64_t> step(n);
  std::vector<double> time(n);
  for (std::size_t i = 0; i < n; ++i) step[i] = series_[i].step, time[i] = series_[i].time;
  h5::Handle obs = h5::create_group(f, "observables");
  auto group = [&](const std::string& name) {
    h5::Handle g = h5::create_group(obs.id(), name);
    h5::write(g.id(), "step", step);
    h5::write(g.id(), "time", time);
    return g;
  };
  auto scalar = [&](const std::string& name, auto get) {
    h5::Handle g = group(name);
    std::vector<decltype(get(series_[0]))> v;
    v.reserve(n);
    for (const auto& r : series_) v.push_back(get(r));
    h5::write(g.id(), "value", v);
  };
  scalar("V_L", [](const SeriesRow& r) { return r.v_l; });
  scalar("kinetic_energy_translational", [](const SeriesRow& r) { return r.ek_trans; });
  scalar("kinetic_energy_rotational", [](const SeriesRow& r) { return r.ek_rot; });
  scalar("kinetic_energy", [](const SeriesRow& r) { return r.ek_trans + r.ek_rot; });
  scalar("elastic_energy", [](const SeriesRow& r) { return r.elastic; });
  scalar("pair_contacts", [](const SeriesRow& r) { return r.pair_contacts; });
  scalar("wall_contacts", [](const SeriesRow& r) { return r.wall_contacts; });
  scalar("contacts", [](const SeriesRow& r) { return r.pair_contacts + r.wall_contacts; });
  scalar("mean_height", [](const SeriesRow& r) { return r.mean_height; });
  scalar("max_overlap", [](const SeriesRow& r) { return r.max_overlap; });
  const char* walls[] = {"force_base", "force_wall_low", "force_wall_high"};
  for (int w = 0; w < (scene_->has_side_walls() ? 3 : 1); ++w) {
    h5::Handle g = group(walls[w]);
    std::vector<double> v(3 * n);
    for (std::size_t i = 0; i < n; ++i)
      v[3 * i] = series_[i].force[w].x, v[3 * i + 1] = series_[i].force[w].y,
            v[3 * i + 2] = series_[i].force[w].z;
    h5::write(g.id(), "value", v.data(), {hsize_t(n), 3});
    h5::attr(g.id(), "doc", "force exerted by the grains on the wall (x, y, z)");
  }
}

void Driver::write_particles(hid_t f, const std::vector<Snapshot>& snaps) const {
  if (!h5::exists(f, "particles/all")) {
    h5::Handle all = h5::create_group(f, "particles/all");
    h5::Handle box = h5::create_group(all.id(), "box");
    h5::attr(box.id(), "dimension", 3);
    h5::attr(
        box.id(), "boundary",
        std::vector<std::string>{"periodic", scene_->periodic_y ? "periodic" : "none", "none"});
    // H5MD edges; z is open (0 = unbounded).
    const std::vector<double> edges{scene_->length, scene_->width, 0.0};
    h5::write(box.id(), "edges", edges);
  }
  h5::Handle all = h5::open_group(f, "particles/all");
  const hsize_t N = sim_->particles().size();
  for (const auto& s : snaps) {
    const std::pair<const char*, const std::vector<Vec3>*> vecs[] = {
        {"position", &s.x}, {"velocity", &s.v}, {"omega", &s.w}};
    for (const auto& [name, v] : vecs) {
      h5::Handle g = h5::exists(all.id(), name) ? h5::open_group(all.id(), name)
                                                : h5::create_group(all.id(), name);
      h5::append(g.id(), "value", reinterpret_cast<const double*>(v->data()), 1, {N, 3});
      h5::append(g.id(), "step", &s.step, 1, {});
      h5::append(g.id(), "time", &s.time, 1, {});
    }
    for (const char* name : {"image", "id"}) {
      h5::Handle g = h5::exists(all.id(), name) ? h5::open_group(all.id(), name)
                                                : h5::create_group(all.id(), name);
      if (std::string(name) == "image")
        h5::append(g.id(), "value", s.image.data(), 1, {N, 3});
      else
        h5::append(g.id(), "value", s.id.data(), 1, {N});
      h5::append(g.id(), "step", &s.step, 1, {});
      h5::append(g.id(), "time", &s.time, 1, {});
    }
  }
}

void Driver::write_xdmf() const {
  const fs::path h5 = fs::path(path_);
  const std::string xmf = (h5.parent_path() / h5.stem()).string() + ".xmf";
  const std::string file = h5.filename().string();
  const std::size_t S = committed_snaps_.size(), N = sim_->particles().size();
  std::ostringstream x;
  x << std::setprecision(17);
  x << "<?xml version=\"1.0\" ?>\n<!DOCTYPE Xdmf SYSTEM \"Xdmf.dtd\" []>\n<Xdmf Version=\"3.0\">\n"
    << " <Domain>\n  <Grid Name=\"particles\" GridType=\"Collection\" "
       "CollectionType=\"Temporal\">\n";
  auto slab = [&](std::size_t k, const char* path, int comps, const char* type, int prec) {
    std::ostringstream d;
    const std::string dims =
        comps > 1 ? std::to_string(N) + " " + std::to_string(comps) : std::to_string(N);
    const std::string full = std::to_string(S) + " " + dims;
    const int rank = comps > 1 ? 3 : 2;
    d << "     <DataItem ItemType=\"HyperSlab\" Dimensions=\"" << dims << "\" Type=\"HyperSlab\">\n"
      << "      <DataItem Dimensions=\"3 " << rank << "\" Format=\"XML\">" << k
      << (rank == 3 ? " 0 0" : " 0") << (rank == 3 ? " 1 1 1 1 " : " 1 1 1 ") << dims
      << "</DataItem>\n"
      << "      <DataItem Dimensions=\"" << full << "\" NumberType=\"" << type << "\" Precision=\""
      << prec << "\" Format=\"HDF\">" << file << ":" << path << "</DataItem>\n     </DataItem>\n";
    return d.str();
  };
  for (std::size_t k = 0; k < S; ++k) {
    x << "   <Grid Name=\"step_" << committed_snaps_[k].first << "\" GridType=\"Uniform\">\n"
      << "    <Time Value=\"" << committed_snaps_[k].second << "\"/>\n"
      << "    <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" << N << "\"/>\n"
      << "    <Geometry GeometryType=\"XYZ\">\n"
      << slab(k, "/particles/all/position/value", 3, "Float", 8) << "    </Geometry>\n";
    const char* attrs[][2] = {{"velocity", "/particles/all/velocity/value"},
                              {"omega", "/particles/all/omega/value"}};
    for (const auto& a : attrs)
      x << "    <Attribute Name=\"" << a[0] << "\" AttributeType=\"Vector\" Center=\"Node\">\n"
        << slab(k, a[1], 3, "Float", 8) << "    </Attribute>\n";
    x << "    <Attribute Name=\"id\" AttributeType=\"Scalar\" Center=\"Node\">\n"
      << slab(k, "/particles/all/id/value", 1, "Int", 8) << "    </Attribute>\n   </Grid>\n";
  }
  x << "  </Grid>\n </Domain>\n</Xdmf>\n";
  const std::string tmp = xmf + ".tmp";
  {
    std::ofstream o(tmp, std::ios::binary | std::ios::trunc);
    o << x.str();
    if (!o) throw RunError("cannot write '" + tmp + "'");
  }
  fs::rename(tmp, xmf);
}

void Driver::commit(const std::string& state, bool final, const Trip* trip) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::string tmp = path_ + ".tmp";
  {
    h5::Quiet quiet;
    h5::Handle f = h5::create_file(tmp);
    write_static(f.id());
    write_observables(f.id());
    if (have_file_) { // the snapshots already on disk, then the new ones
      h5::Handle old = h5::open_file(path_, false);
      if (h5::exists(old.id(), "particles") &&
          H5Ocopy(old.id(), "particles", f.id(), "particles", H5P_DEFAULT, H5P_DEFAULT) < 0)
        throw RunError("cannot copy the snapshots of '" + path_ + "' into '" + tmp + "'");
    }
    write_particles(f.id(), pending_);
    {
      h5::Handle cg = h5::create_group(f.id(), "checkpoint");
      io::save_engine_state(cg.id(), sim_->state());
      h5::Handle dg = h5::create_group(cg.id(), "driver");
      h5::attr(dg.id(), "steady", ds_.steady);
      h5::attr(dg.id(), "steady_since", ds_.steady_since);
      h5::attr(dg.id(), "average_start", static_cast<long long>(ds_.average_start));
      h5::attr(dg.id(), "end_step", static_cast<long long>(ds_.end_step));
      h5::attr(dg.id(), "fallback_average", ds_.fallback_average);
      h5::attr(dg.id(), "wall_seconds", ds_.wall_seconds);
      h5::attr(dg.id(), "resumes", ds_.resumes);
      h5::attr(dg.id(), "interrupted_by",
               out_.interrupted_by ? signal_name(out_.interrupted_by) : std::string());
      h5::write(dg.id(), "vl_samples", ds_.vl_samples);
      h5::write(dg.id(), "rejected_steady", ds_.rejected_steady);
      h5::Handle dd = h5::create_group(cg.id(), "diagnostics");
      diag_->save(dd.id());
    }
    if (trip) {
      h5::Handle tg = h5::create_group(f.id(), "tripwire");
      h5::attr(tg.id(), "reason", trip->reason);
      h5::attr(tg.id(), "message", trip->message);
      h5::attr(tg.id(), "step", static_cast<long long>(sim_->step_count()));
      h5::attr(tg.id(), "time", sim_->time());
      h5::attr(tg.id(), "count", static_cast<long long>(trip->count));
      const Particles& p = sim_->particles();
      std::vector<std::int64_t> ids, idx;
      std::vector<Vec3> xs, vs;
      for (std::size_t i : trip->grains) {
        idx.push_back(static_cast<std::int64_t>(i));
        ids.push_back(p.id[i]);
        xs.push_back(p.x[i]);
        vs.push_back(p.v[i]);
      }
      h5::write(tg.id(), "id", ids);
      h5::write(tg.id(), "index", idx);
      h5::write(tg.id(), "position", reinterpret_cast<const double*>(xs.data()),
                {hsize_t(xs.size()), 3});
      h5::write(tg.id(), "velocity", reinterpret_cast<const double*>(vs.data()),
                {hsize_t(vs.size()), 3});
    }
    const runfile::RunSummary sum = make_summary(state, final);
    runfile::write_run_summary(f.id(), sum);
    {
      // Not in /summary: every attribute there is read back as a named scalar.
      h5::Handle sg = h5::create_group(f.id(), "run");
      const double dt = contacts_.dt;
      h5::attr(sg.id(), "average_start",
               ds_.average_start >= 0 ? double(ds_.average_start) * dt : kNaN);
      h5::attr(sg.id(), "average_end", ds_.average_start >= 0 ? double(ds_.end_step) * dt : kNaN);
      h5::attr(sg.id(), "average_samples", static_cast<long long>(ds_.vl_samples.size()));
      h5::attr(sg.id(), "fallback_average", ds_.fallback_average);
      h5::attr(sg.id(), "steady_refused_at", ds_.rejected_steady);
      h5::attr(sg.id(), "mode", scene_->mode);
      h5::attr(sg.id(), "grains", static_cast<long long>(sim_->particles().size()));
    }
    if (final) diag_->write_hdf5(f.id());
    out_.v_l = sum.scalars.at("V_L").value;
    out_.v_l_stderr = sum.scalars.at("V_L").stderr_;
    if (H5Fflush(f.id(), H5F_SCOPE_GLOBAL) < 0)
      throw RunError("cannot flush '" + tmp + "' (disk full?)");
  }
  fsync_path(tmp, false);
  std::error_code ec;
  fs::rename(tmp, path_, ec);
  if (ec) throw RunError("cannot rename '" + tmp + "' to '" + path_ + "': " + ec.message());
  const fs::path dir = fs::absolute(fs::path(path_)).parent_path();
  fsync_path(dir.string(), true);
  have_file_ = true;
  for (const auto& s : pending_) committed_snaps_.push_back({s.step, s.time});
  pending_.clear();
  write_xdmf();
  const auto t1 = std::chrono::steady_clock::now();
  last_commit_ = t1;
  ++out_.checkpoints;
  out_.checkpoint_seconds += std::chrono::duration<double>(t1 - t0).count();
  out_.last_file_bytes = static_cast<double>(fs::file_size(path_));
}

void Driver::trip(const Trip& t) {
  pending_.push_back(snapshot());
  out_.state = "tripped";
  commit("tripped", false, &t);
  std::ostringstream os;
  os << "tripwire (" << t.reason << ") at t = " << sim_->time() << ", step " << sim_->step_count()
     << ": " << t.message << ". The state at the trip is checkpointed in " << path_
     << " (state \"tripped\"; /tripwire lists the grains)";
  throw RunError(os.str());
}

RunOutcome Driver::run() {
  session_start_ = utc_now_iso();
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
      if (sample) {
        diag_->sample(*sim_, tally, want_records ? &records : nullptr);
        ds_.vl_samples.push_back(sim_->mean_velocity_x());
      }
      if (snapshot_step) pending_.push_back(snapshot());
      output_seconds_ +=
          std::chrono::duration<double>(std::chrono::steady_clock::now() - o0).count();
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
      commit("running", false);
      progress.finish();
      out_.state = "running";
      break;
    }
    if (checkpoint && k < ds_.end_step) {
      ds_.wall_seconds = wall_before + wall_now();
      commit("running", false);
    }
  }
  out_.wall_seconds = wall_now();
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
  out_.output_seconds = output_seconds_;
  return out_;
}

} // namespace

RunOutcome run_scene(const RunOptions& options, const RunControl& control) {
  Driver d(options, control);
  return d.run();
}

std::string interruption_name(int interrupted_by) {
  return signal_name(interrupted_by);
}

} // namespace chute::dem
