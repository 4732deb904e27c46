// The observables series of a run (/observables): one row per series step, and what the run
// decides on it: the steady state (run_steady.hpp's detector), an until_steady average refused
// when it drifted, and how far from steady a run ended (velocity_trend).
#include <algorithm>
#include <cmath>

#include "run_driver.hpp"

namespace chute::dem::driver {

SeriesRow Driver::measure(const StepTally& t) const {
  SeriesRow r;
  r.step = sim_->step_count();
  r.time = sim_->time();
  r.v_l = sim_->mean_velocity_x();
  r.ek_trans = sim_->kinetic_translational();
  r.ek_rot = sim_->kinetic_rotational();
  r.elastic = t.elastic_energy;
  r.springs_inexact = static_cast<std::int64_t>(t.springs_inexact);
  r.elastic_inexact = t.elastic_inexact;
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

} // namespace chute::dem::driver
