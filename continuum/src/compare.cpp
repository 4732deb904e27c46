#include "chute/continuum/compare.hpp"

#include <algorithm>
#include <cmath>

#include "chute/common/error.hpp"
#include "chute/continuum/lumped.hpp"
#include "chute/continuum/spin_up.hpp"
#include "chute/continuum/transverse.hpp"

namespace chute::continuum {

double profile_rms_relative(const std::vector<double>& ym, const std::vector<double>& vm,
                            const std::vector<double>& yd, const std::vector<double>& vd) {
  if (ym.size() < 2 || ym.size() != vm.size() || yd.empty() || yd.size() != vd.size()) return kNaN;
  double num = 0.0, den = 0.0;
  for (size_t k = 0; k < yd.size(); ++k) {
    const double y = std::clamp(yd[k], ym.front(), ym.back());
    const size_t j =
        std::min<size_t>(std::upper_bound(ym.begin(), ym.end(), y) - ym.begin(), ym.size() - 1);
    const size_t i = j - 1;
    const double w = (y - ym[i]) / (ym[j] - ym[i]);
    const double m = (1.0 - w) * vm[i] + w * vm[j];
    num += (m - vd[k]) * (m - vd[k]);
    den += vd[k] * vd[k];
  }
  return den > 0.0 ? std::sqrt(num / den) : kNaN;
}

RunComparison compare_run(const Calibration& calib, const chute::runfile::RunSummary& run,
                          const CompareOptions& opt, const chute::runfile::SpinUpSeries* spin_up) {
  RunComparison rc;
  rc.path = run.path;
  rc.holdup = run.holdup;
  rc.angle_deg = run.angle_deg;
  rc.width = run.width;
  auto tolerance = [&](const std::string& key) {
    const auto it = opt.tolerance_for.find(key);
    return it == opt.tolerance_for.end() ? opt.tolerance : it->second;
  };
  const bool usable_unsteady = opt.include_unsteady && (run.state == "finished");
  if (!run.steady && !usable_unsteady) {
    rc.outcome = "skipped";
    rc.reason = "not steady (state " + run.state + ", regime " + run.regime + ")";
    return rc;
  }
  // Quasi-steady comparison: the reason travels with the outcome so no report hides it.
  if (!run.steady) rc.reason = "DEM run not steady (compared anyway: --include-unsteady)";
  if (!std::isfinite(run.holdup) || !std::isfinite(run.angle_deg)) {
    rc.outcome = "skipped";
    rc.reason = "the summary has no holdup or angle_deg";
    return rc;
  }
  if (!run.width_recorded) {
    rc.outcome = "skipped";
    rc.reason = "the summary records no width (summary@width; NaN there means periodic in y): "
                "refused rather than compared as a periodic channel";
    return rc;
  }
  if (!run.has("V_L")) {
    rc.outcome = "skipped";
    rc.reason = "the summary has no V_L";
    return rc;
  }
  Scene scene{run.holdup, rad(run.angle_deg), run.width};
  try {
    validate(scene);
  } catch (const InputError& e) {
    rc.outcome = "skipped";
    rc.reason = e.what();
    return rc;
  }
  const Prediction p = opt.model == "transverse" && scene.has_walls()
                           ? predict_transverse(calib, scene, opt.transverse, opt.lumped)
                           : predict_lumped(calib, scene, opt.lumped);
  rc.model_status = to_string(p.status);
  if (p.status != Status::steady) {
    rc.outcome = "fail";
    rc.reason = "the DEM run is steady but the model predicts " + rc.model_status;
    if (p.status == Status::runaway)
      rc.reason += " (limiting angle " + json_number(deg(p.limiting_angle)) + " deg for this H)";
    return rc;
  }
  auto add = [&](const char* key, double model) {
    if (!run.has(key)) return;
    Metric m;
    m.key = key;
    m.dem = run.scalars.at(key).value;
    m.dem_stderr = run.scalars.at(key).stderr_;
    m.model = model;
    m.rel_error = std::abs(model - m.dem) / std::abs(m.dem);
    m.pass = m.rel_error <= tolerance(key);
    rc.metrics.push_back(m);
  };
  std::string transverse_status; // set when the transverse model has no steady profile
  add("V_L", p.V_L);
  add("V_b", p.V_b);
  add("mu_b", p.mu_b);
  if (opt.wall_metrics && scene.has_walls()) {
    add("V_w", p.V_w);
    add("mu_w", p.mu_w);
    add("lambda", p.lambda);
  }
  const auto y = run.profiles.find("y"), vx = run.profiles.find("vx_y");
  if (scene.has_walls() && y != run.profiles.end() && vx != run.profiles.end() &&
      y->second.size() == vx->second.size() && !y->second.empty()) {
    const Prediction t =
        p.model == "transverse" ? p : predict_transverse(calib, scene, opt.transverse, opt.lumped);
    Metric m;
    m.key = "profile_vx_y";
    if (t.status == Status::steady) {
      m.rel_error = profile_rms_relative(t.y, t.vx_y, y->second, vx->second);
      m.pass = m.rel_error <= tolerance(m.key);
      if (opt.keep_curves) {
        rc.curves.y_dem = y->second;
        rc.curves.vx_dem = vx->second;
        rc.curves.y_model = t.y;
        rc.curves.vx_model = t.vx_y;
      }
    } else {
      transverse_status = to_string(t.status);
    }
    rc.metrics.push_back(m);
  }
  if (opt.spin_up && spin_up && run.steady) {
    if (!spin_up->from_rest) {
      rc.notes.push_back("spin-up not compared: " + spin_up->why);
    } else {
      // The figure's samples: every k-th of the DEM's, one integration for times and curve.
      std::vector<double> at;
      std::vector<size_t> at_index;
      if (opt.keep_curves && !spin_up->time.empty()) {
        const size_t n = std::min(spin_up->time.size(), spin_up->v_l.size());
        const size_t stride = std::max<size_t>(1, (n + kCurvePoints - 1) / kCurvePoints);
        for (size_t i = 0; i < n; i += stride)
          if (spin_up->time[i] >= 0.0 && (at.empty() || spin_up->time[i] > at.back())) {
            at.push_back(spin_up->time[i]);
            at_index.push_back(i);
          }
      }
      const SpinUp model =
          continuum::spin_up(LumpedModel(calib, scene), opt.lumped, {0.5, 0.9}, at);
      if (opt.keep_curves && model.v.size() == at.size()) {
        rc.curves.t = at;
        rc.curves.v_l_model = model.v;
        for (size_t i : at_index) rc.curves.v_l_dem.push_back(spin_up->v_l[i]);
      }
      const double v_dem = run.value("V_L");
      for (size_t k = 0; k < model.fractions.size(); ++k) {
        Metric m;
        m.key = k == 0 ? "t50" : "t90";
        m.dem = first_crossing(spin_up->time, spin_up->v_l, model.fractions[k] * v_dem);
        m.model = model.t_reach[k];
        m.rel_error = std::abs(m.model - m.dem) / std::abs(m.dem);
        m.pass = m.rel_error <= tolerance(m.key);
        rc.metrics.push_back(m);
      }
    }
  }
  rc.outcome = "pass";
  for (const auto& m : rc.metrics)
    if (!m.pass) {
      rc.outcome = "fail";
      rc.reason += (rc.reason.empty() ? "" : ", ") + m.key +
                   (m.key == "profile_vx_y" && !transverse_status.empty()
                        ? ": the transverse model predicts " + transverse_status
                        : " off by " + json_number(m.rel_error * 100.0, 3) + " %");
    }
  return rc;
}

} // namespace chute::continuum
