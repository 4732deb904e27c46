// Continuing a run file (`chute dem run --resume`): the scene, engine state, driver state,
// provenance, series and snapshot list come back from the file; only run limits and
// bookkeeping may change (resumable_keys), so the resumed run takes the steps it would have.
#include <algorithm>
#include <cstdio>
#include <filesystem>

#include "chute/common/error.hpp"
#include "chute/dem/io/checkpoint.hpp"
#include "run_driver.hpp"

namespace chute::dem::driver {
namespace {

namespace fs = std::filesystem;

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

} // namespace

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
  {
    // Another engine's run (an import cut short) has none of its contact springs here.
    std::string engine = "chute";
    if (h5::exists(f.id(), "provenance")) {
      h5::Handle pg = h5::open_group(f.id(), "provenance");
      h5::read_attr(pg.id(), "engine", engine);
    }
    if (engine != "chute")
      throw InputError("'" + path_ + "' was stepped by " + engine +
                       " and imported; chute cannot go on from it (import it again)");
  }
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
  // Absent in files of older binaries: their sessions count in wall_seconds only.
  h5::read_attr(dg.id(), "stepping_seconds", ds_.split.stepping);
  h5::read_attr(dg.id(), "diagnostics_seconds", ds_.split.diagnostics);
  h5::read_attr(dg.id(), "output_seconds", ds_.split.output);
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

} // namespace chute::dem::driver
