// The run file of `chute dem run`: its layout (docs/runs.md, "Run file layout"; H5MD-like
// particles, observables, scene, parameters, provenance, checkpoint, summary) and the commit
// that writes it whole at every checkpoint (with its XDMF views, io_xdmf.cpp). The rest of the
// driver is listed in run_driver.hpp.
#include <algorithm>
#include <chrono>
#include <csignal>
#include <filesystem>
#include <numeric>

#include "chute/common/error.hpp"
#include "chute/common/provenance.hpp"
#include "chute/common/version.hpp"
#include "chute/dem/io/checkpoint.hpp"
#include "chute/dem/io/xdmf.hpp"
#include "chute/dem/statistics.hpp"
#include "chute/dem/units.hpp"
#include "run_driver.hpp"

namespace chute::dem {

std::string interruption_name(int s) {
  return s == SIGINT    ? "SIGINT"
         : s == SIGTERM ? "SIGTERM"
         : s < 0        ? "--stop-after"
                        : "signal " + std::to_string(s);
}

namespace driver {

namespace fs = std::filesystem;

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
    h5::attr(g.id(), "force_loop", opt_.replay ? opt_.replay->engine() : sim_->force_loop_name());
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
    h5::attr(g.id(), "stepping_seconds", ds_.split.stepping);
    h5::attr(g.id(), "diagnostics_seconds", ds_.split.diagnostics);
    h5::attr(g.id(), "output_seconds", ds_.split.output);
    h5::attr(g.id(), "sessions", ds_.sessions);
    // Who stepped the grains: chute, or the engine whose recorded run was replayed.
    if (!opt_.replay)
      h5::attr(g.id(), "engine", std::string("chute"));
    else
      for (const auto& [key, value] : opt_.replay->provenance())
        h5::attr(g.id(), key.c_str(), value);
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
  {
    // Which springs the number holds: all of them, exactly, when chute stepped; a replay says
    // (and gives, per row, the contacts whose tangential spring it does not hold exactly and
    // their part of the number).
    const std::string part = opt_.replay ? opt_.replay->elastic_energy_includes() : std::string();
    h5::Handle g = h5::open_group(obs.id(), "elastic_energy");
    h5::attr(g.id(), "includes",
             part.empty() ? std::string("every spring: normal and tangential, pairs and walls")
                          : part);
  }
  if (opt_.replay) {
    scalar("elastic_energy_inexact_contacts", [](const SeriesRow& r) { return r.springs_inexact; });
    scalar("elastic_energy_inexact_part", [](const SeriesRow& r) { return r.elastic_inexact; });
  }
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

void Driver::commit(const std::string& state, bool final, const Trip* trip) {
  const auto t0 = std::chrono::steady_clock::now();
  write_atomically(path_, [&](const h5::Handle& f, const std::string& tmp) {
    write_static(f.id());
    write_observables(f.id());
    if (have_file_) { // the snapshots already on disk, then the new ones
      h5::Handle old = h5::open_file(path_, false);
      if (h5::exists(old.id(), "particles") &&
          H5Ocopy(old.id(), "particles", f.id(), "particles", H5P_DEFAULT, H5P_DEFAULT) < 0)
        throw RunError("cannot copy the snapshots of '" + path_ + "' into '" + tmp + "'");
    }
    write_particles(f.id(), pending_);
    io::write_xdmf_views(f.id());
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
      h5::attr(dg.id(), "stepping_seconds", ds_.split.stepping);
      h5::attr(dg.id(), "diagnostics_seconds", ds_.split.diagnostics);
      h5::attr(dg.id(), "output_seconds", ds_.split.output);
      h5::attr(dg.id(), "resumes", ds_.resumes);
      h5::attr(dg.id(), "interrupted_by",
               out_.interrupted_by ? interruption_name(out_.interrupted_by) : std::string());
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
  });
  have_file_ = true;
  for (const auto& s : pending_) committed_snaps_.push_back({s.step, s.time});
  pending_.clear();
  io::write_xdmf(path_, committed_snaps_, sim_->particles().size());
  const auto t1 = std::chrono::steady_clock::now();
  last_commit_ = t1;
  ++out_.checkpoints;
  out_.checkpoint_seconds += std::chrono::duration<double>(t1 - t0).count();
  out_.last_file_bytes = static_cast<double>(fs::file_size(path_));
}

} // namespace driver
} // namespace chute::dem
