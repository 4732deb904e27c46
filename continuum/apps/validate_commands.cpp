// `chute validate RUNS... --train-holdups 4,8`: the reduced model out of sample. The closures are
// fitted (calibration library) on the runs at the training holdups only, written as a calibration
// file, read back by the continuum library (the file is the one interface between the two), and
// the held-out runs are predicted; then the reverse split. Per held-out run: V_L, V_b, V_w, mu_b,
// mu_w, lambda, the transverse profile and the phase (arrested / steady / runaway) against the
// DEM's; per held-out holdup the onset angle. docs/continuum.md, "Out-of-sample validation".
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <limits>
#include <memory>
#include <set>
#include <sstream>

#include "chute/calibration/data.hpp"
#include "chute/calibration/fits.hpp"
#include "chute/calibration/output.hpp"
#include "chute/cli/registry.hpp"
#include "chute/common/error.hpp"
#include "chute/continuum/calibration.hpp"
#include "chute/continuum/compare.hpp"
#include "chute/continuum/lumped.hpp"
#include "chute/runfile/summary.hpp"

namespace chute::cli {
namespace {
namespace cm = chute::continuum;
namespace cal = chute::calibration;
namespace fs = std::filesystem;

constexpr double kInf = std::numeric_limits<double>::infinity();
// The metrics in table order; targets from the options (inf: reported, not judged).
const char* const kMetrics[] = {"V_L",    "V_b",          "V_w", "mu_b",
                                "mu_w",   "lambda",       "profile_vx_y",
                                "t50",    "t90"};

struct Options {
  std::vector<std::string> runs;
  std::vector<double> train_holdups;
  std::string out_dir, model = "lumped", wall_load = "direct", wall_velocity = "linear";
  double tol_vl = 0.10, tol_boundary = 0.15, tol_profile = 0.15, tol_spin_up = 0.20;
  double onset_deg = 1.0;
  bool one_way = false, json = false;
};

// What the DEM run says the flow does: arrested, steady, not steady (accelerating to its time
// limit), or unusable (a run that never finished).
std::string dem_phase(const runfile::RunSummary& r) {
  if (r.regime == "arrested") return "arrested";
  if (r.steady) return "steady";
  if (r.state == "finished") return "not steady";
  return "unusable (state " + r.state + ")";
}

bool phases_agree(const std::string& dem, const std::string& model) {
  return (dem == "arrested" && model == "arrested") || (dem == "steady" && model == "steady") ||
         (dem == "not steady" && model == "runaway");
}

struct HeldOut {
  runfile::RunSummary run;
  std::string dem, model; // phases
  cm::RunComparison cmp;  // metrics when both are steady (and the DEM flows)
  std::string verdict;    // pass | fail | skipped
  std::string reason;
};

struct Onset {
  double holdup = 0;
  double dem_arrested = -kInf, dem_flowing = kInf; // largest arrested, smallest flowing angle
  double model = cm::kNaN;                          // the model's onset angle (deg); NaN: none
  std::string verdict;                              // agree | disagree | not bracketed
};

struct Direction {
  std::vector<double> train, held;
  std::vector<std::string> train_paths;
  std::string calib_path, calib_error;
  std::vector<std::string> calib_notes;
  std::vector<HeldOut> runs;
  std::vector<Onset> onsets;
};

std::string label(const std::vector<double>& hs) {
  std::ostringstream os;
  for (size_t i = 0; i < hs.size(); ++i) os << (i ? "+" : "") << "H" << hs[i];
  return os.str();
}

bool in(const std::vector<double>& hs, double h) {
  return std::any_of(hs.begin(), hs.end(), [h](double x) { return std::abs(x - h) < 1e-9; });
}

// The model's onset angle at holdup h: where its status changes from arrested to flowing,
// bisected to 0.01 deg in [0.5, 60] deg. NaN when it never flows or never arrests there.
double model_onset_deg(const cm::Calibration& c, double h, double width, cm::LumpedOptions lo) {
  lo.find_limiting_angle = false;
  auto flows = [&](double a) {
    return cm::predict_lumped(c, {h, cm::rad(a), width}, lo).status != cm::Status::arrested;
  };
  double lo_a = 0.5, hi_a = 60.0;
  if (flows(lo_a) || !flows(hi_a)) return cm::kNaN;
  while (hi_a - lo_a > 0.01) {
    const double mid = 0.5 * (lo_a + hi_a);
    (flows(mid) ? hi_a : lo_a) = mid;
  }
  return 0.5 * (lo_a + hi_a);
}

void run_direction(const Options& o, const std::vector<runfile::RunSummary>& all, Direction& d) {
  for (const auto& r : all)
    if (in(d.train, r.holdup)) d.train_paths.push_back(r.path);
  d.calib_path = (fs::path(o.out_dir) / ("calibration_train_" + label(d.train) + ".toml")).string();
  cm::Calibration calib;
  try {
    cal::InputSet inputs = cal::read_inputs(d.train_paths);
    cal::ClosureOptions copt;
    const double wf = cal::common_wall_friction(inputs.runs);
    copt.friction.mu_sat = std::isfinite(wf) ? wf : cal::paper::mu_sat;
    copt.wall_load.route = o.wall_load;
    copt.wall_velocity = o.wall_velocity;
    const cal::Closures c = cal::fit_closures(inputs, copt);
    if (!c.friction || !c.friction->ok())
      throw RunError("the mu(Fr) fit on " + label(d.train) + " is not usable (" +
                     (c.friction ? cal::status_word(*c.friction) : std::string("no data")) + ")");
    // Asked for, the saturating V_w must be in the file: the linear line would stand in silently.
    if (o.wall_velocity == "saturating" && !(c.wall_velocity && c.wall_velocity->ok()))
      throw RunError("the saturating V_w fit on " + label(d.train) + " is not usable (" +
                     (c.wall_velocity ? cal::status_word(*c.wall_velocity)
                                      : std::string("too few runs with V_w")) +
                     ")");
    cal::write_calibration_file(d.calib_path, c, cal::Provenance::current(d.train_paths));
    calib = cm::read_calibration(d.calib_path);
    d.calib_notes = c.notes;
    for (const auto& n : calib.notes) d.calib_notes.push_back(n);
  } catch (const std::exception& e) {
    d.calib_error = e.what();
  }

  cm::CompareOptions opt;
  opt.model = o.model;
  opt.wall_metrics = true;
  opt.tolerance = kInf;
  opt.spin_up = true;
  opt.keep_curves = true; // validate.json carries what the figures draw
  opt.tolerance_for = {{"V_L", o.tol_vl},           {"V_b", o.tol_boundary},
                       {"V_w", o.tol_boundary},     {"profile_vx_y", o.tol_profile},
                       {"t50", o.tol_spin_up},      {"t90", o.tol_spin_up}};
  for (const auto& r : all) {
    if (!in(d.held, r.holdup)) continue;
    HeldOut h;
    h.run = r;
    h.dem = dem_phase(r);
    if (!d.calib_error.empty()) {
      h.verdict = "skipped";
      h.reason = "no calibration: " + d.calib_error;
      d.runs.push_back(std::move(h));
      continue;
    }
    try { // one run the model cannot take does not hide the others
      const cm::Scene scene{r.holdup, cm::rad(r.angle_deg), r.width};
      const cm::Prediction p = cm::predict_lumped(calib, scene, opt.lumped);
      h.model = cm::to_string(p.status);
      if (h.dem.rfind("unusable", 0) == 0) {
        h.verdict = "skipped";
        h.reason = "the DEM run is " + h.dem;
      } else if (!phases_agree(h.dem, h.model)) {
        h.verdict = "fail";
        h.reason = "phase: DEM " + h.dem + ", model " + h.model;
      } else if (h.dem == "steady") {
        runfile::SpinUpSeries series;
        try {
          series = runfile::read_spin_up_series(r.path);
        } catch (const std::exception& e) {
          series.from_rest = false;
          series.why = e.what();
        }
        h.cmp = cm::compare_run(calib, r, opt, &series);
        h.verdict = h.cmp.outcome;
        h.reason = h.cmp.reason;
        for (const auto& n : h.cmp.notes) h.reason += (h.reason.empty() ? "" : "; ") + n;
      } else {
        h.verdict = "pass";
        h.reason = "phase only (DEM " + h.dem + ")";
      }
    } catch (const std::exception& e) {
      h.verdict = "fail";
      h.reason = std::string("the model failed: ") + e.what();
    }
    d.runs.push_back(std::move(h));
  }

  if (!d.calib_error.empty()) return;
  for (const double hh : d.held) {
    Onset on;
    on.holdup = hh;
    double width = 68.0;
    for (const auto& h : d.runs) {
      if (std::abs(h.run.holdup - hh) > 1e-9) continue;
      width = h.run.width;
      if (h.dem == "arrested") on.dem_arrested = std::max(on.dem_arrested, h.run.angle_deg);
      if (h.dem == "steady" || h.dem == "not steady")
        on.dem_flowing = std::min(on.dem_flowing, h.run.angle_deg);
    }
    on.model = model_onset_deg(calib, hh, width, opt.lumped);
    if (!std::isfinite(on.dem_arrested) || !std::isfinite(on.dem_flowing) ||
        on.dem_arrested >= on.dem_flowing)
      on.verdict = "not bracketed by the DEM";
    else
      on.verdict = std::isfinite(on.model) && on.model >= on.dem_arrested - o.onset_deg &&
                           on.model <= on.dem_flowing + o.onset_deg
                       ? "agree"
                       : "disagree";
    d.onsets.push_back(on);
  }
}

const cm::Metric* metric(const HeldOut& h, const std::string& key) {
  for (const auto& m : h.cmp.metrics)
    if (m.key == key) return &m;
  return nullptr;
}

std::string pct(const cm::Metric* m) {
  if (!m || !std::isfinite(m->rel_error)) return "-";
  std::ostringstream os;
  os << std::fixed << std::setprecision(1) << 100.0 * m->rel_error << (m->pass ? "" : "!");
  return os.str();
}

std::string fixed(double v, int digits) {
  if (!std::isfinite(v)) return "-";
  std::ostringstream os;
  os << std::fixed << std::setprecision(digits) << v;
  return os.str();
}

// One Markdown table per direction (also what the terminal shows): errors in %, "!" past target.
void write_markdown(std::ostream& os, const Options& o, const std::vector<Direction>& ds) {
  os << "Model " << o.model << ", wall load calibrated " << o.wall_load << ", wall velocity "
     << o.wall_velocity << "; targets: V_L " << 100 * o.tol_vl << " %, V_b and V_w "
     << 100 * o.tol_boundary << " %, v_x(y) RMS " << 100 * o.tol_profile
     << " %, spin-up times t50 and t90 (V_L at 50 and 90 % of steady, from rest) "
     << 100 * o.tol_spin_up
     << " % (errors in %; ! misses its target; mu_b, mu_w, lambda reported only).\n";
  for (const auto& d : ds) {
    os << "\n### Trained on " << label(d.train) << " (" << d.train_paths.size()
       << " runs), predicting " << label(d.held) << "\n\n";
    if (!d.calib_error.empty()) os << "No calibration: " << d.calib_error << "\n\n";
    else os << "Calibration: `" << d.calib_path << "`\n\n";
    os << "| run | H | θ (deg) | DEM | model | V_L DEM | V_L model | V_L | V_b | V_w | μ_b | μ_w | "
          "λ | v_x(y) | t50 | t90 | verdict |\n"
          "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
    for (const auto& h : d.runs) {
      const cm::Metric* vl = metric(h, "V_L");
      os << "| " << fs::path(h.run.path).filename().string() << " | " << h.run.holdup << " | " << h.run.angle_deg << " | " << h.dem << " | "
         << (h.model.empty() ? "-" : h.model) << " | " << fixed(vl ? vl->dem : cm::kNaN, 2)
         << " | " << fixed(vl ? vl->model : cm::kNaN, 2);
      for (const char* k : kMetrics) os << " | " << pct(metric(h, k));
      os << " | " << h.verdict << (h.reason.empty() ? "" : ": " + h.reason) << " |\n";
    }
    if (!d.onsets.empty()) {
      os << "\n| H | DEM onset (deg) | model onset (deg) | within " << o.onset_deg
         << " deg |\n|---|---|---|---|\n";
      for (const auto& on : d.onsets)
        os << "| " << on.holdup << " | "
           << (std::isfinite(on.dem_arrested) ? fixed(on.dem_arrested, 1) : std::string("?"))
           << " – "
           << (std::isfinite(on.dem_flowing) ? fixed(on.dem_flowing, 1) : std::string("?"))
           << " | " << fixed(on.model, 2) << " | " << on.verdict << " |\n";
    }
  }
}

std::string write_json(const Options& o, const std::vector<Direction>& ds) {
  cal::Json j;
  j.begin_object().string("model", o.model).string("wall_load", o.wall_load)
      .string("wall_velocity", o.wall_velocity);
  j.begin_object("targets")
      .number("V_L", o.tol_vl)
      .number("V_b", o.tol_boundary)
      .number("V_w", o.tol_boundary)
      .number("profile_vx_y", o.tol_profile)
      .number("t50", o.tol_spin_up)
      .number("t90", o.tol_spin_up)
      .number("onset_deg", o.onset_deg)
      .end_object();
  j.begin_array("splits");
  for (const auto& d : ds) {
    j.begin_object().numbers("train_holdups", d.train).numbers("held_out_holdups", d.held);
    j.strings("train_runs", d.train_paths).string("calibration", d.calib_path);
    j.string("calibration_error", d.calib_error).strings("calibration_notes", d.calib_notes);
    j.begin_array("runs");
    for (const auto& h : d.runs) {
      j.begin_object().string("path", h.run.path).number("holdup", h.run.holdup);
      j.number("angle_deg", h.run.angle_deg).string("dem_phase", h.dem);
      j.string("dem_regime", h.run.regime).string("model_status", h.model);
      j.string("verdict", h.verdict).string("reason", h.reason);
      j.begin_object("metrics");
      for (const auto& m : h.cmp.metrics)
        j.begin_object(m.key)
            .number("dem", m.dem)
            .number("dem_stderr", m.dem_stderr)
            .number("model", m.model)
            .number("rel_error", m.rel_error)
            .boolean("pass", m.pass)
            .end_object();
      j.end_object();
      const auto& c = h.cmp.curves;
      j.begin_object("curves")
          .numbers("t", c.t)
          .numbers("V_L_dem", c.v_l_dem)
          .numbers("V_L_model", c.v_l_model)
          .numbers("y_dem", c.y_dem)
          .numbers("vx_y_dem", c.vx_dem)
          .numbers("y_model", c.y_model)
          .numbers("vx_y_model", c.vx_model)
          .end_object();
      j.end_object();
    }
    j.end_array().begin_array("onsets");
    for (const auto& on : d.onsets)
      j.begin_object()
          .number("holdup", on.holdup)
          .number("dem_largest_arrested_deg", on.dem_arrested)
          .number("dem_smallest_flowing_deg", on.dem_flowing)
          .number("model_onset_deg", on.model)
          .string("verdict", on.verdict)
          .end_object();
    j.end_array().end_object();
  }
  j.end_array().end_object();
  return j.str();
}

void write_text(const fs::path& p, const std::string& text) {
  std::ofstream f(p);
  f << text;
  if (!f) throw InputError("cannot write '" + p.string() + "'");
}

void run_validate(Options& o) {
  auto positive = [](const char* key, double v) {
    if (!(v > 0.0 && std::isfinite(v)))
      throw InputError(out_of_range_message(key, std::to_string(v), "(0, inf)"));
  };
  positive("--tol-vl", o.tol_vl);
  positive("--tol-boundary", o.tol_boundary);
  positive("--tol-profile", o.tol_profile);
  positive("--tol-spin-up", o.tol_spin_up);
  positive("--onset-tolerance", o.onset_deg);
  std::set<std::string> seen;
  std::vector<runfile::RunSummary> all;
  std::vector<double> holdups;
  for (const auto& p : o.runs) {
    if (!seen.insert(fs::weakly_canonical(p).string()).second)
      throw InputError("run file '" + p + "' is given twice (it would count twice)");
    all.push_back(runfile::read_run_summary(p));
    const auto& r = all.back();
    if (!std::isfinite(r.holdup) || !std::isfinite(r.angle_deg) || !r.width_recorded)
      throw InputError("'" + p + "': its summary lacks holdup, angle_deg or width");
    if (!in(holdups, r.holdup)) holdups.push_back(r.holdup);
  }
  std::sort(holdups.begin(), holdups.end());
  std::ostringstream have;
  for (double h : holdups) have << " " << h;
  Direction fwd;
  for (double h : o.train_holdups) {
    if (!in(holdups, h))
      throw InputError("--train-holdups: no run at H = " + std::to_string(h) +
                       " among the inputs (their holdups:" + have.str() + ")");
    if (!in(fwd.train, h)) fwd.train.push_back(h);
  }
  for (double h : holdups)
    if (!in(fwd.train, h)) fwd.held.push_back(h);
  std::sort(fwd.train.begin(), fwd.train.end());
  if (fwd.held.empty())
    throw InputError("--train-holdups takes every holdup of the inputs (" + have.str() +
                     " ): nothing is left to predict out of sample");
  std::vector<Direction> ds{fwd};
  if (!o.one_way) ds.push_back(Direction{fwd.held, fwd.train, {}, "", "", {}, {}, {}});
  fs::create_directories(o.out_dir);
  for (auto& d : ds) run_direction(o, all, d);

  std::ostringstream md;
  write_markdown(md, o, ds);
  const std::string json = write_json(o, ds);
  write_text(fs::path(o.out_dir) / "validate.md", md.str());
  write_text(fs::path(o.out_dir) / "validate.json", json + "\n");
  if (o.json)
    std::cout << json << "\n";
  else
    std::cout << md.str() << "\nwrote " << (fs::path(o.out_dir) / "validate.md").string()
              << " and validate.json\n";

  int failed = 0, judged = 0;
  for (const auto& d : ds) {
    for (const auto& h : d.runs)
      if (h.verdict != "skipped") ++judged, failed += h.verdict == "fail";
    for (const auto& on : d.onsets) failed += on.verdict == "disagree";
  }
  if (judged == 0) throw RunError("validate: no held-out run could be judged");
  if (failed)
    throw RunError("validate: " + std::to_string(failed) +
                   " held-out runs or onset angles miss their targets (see the table)");
}

} // namespace

void add_validate_commands(CLI::App& app) {
  auto o = std::make_shared<Options>();
  auto* c = app.add_subcommand(
      "validate", "The reduced model out of sample: fit the closures on the runs at some holdups, "
                  "predict the others (and the reverse); exit 1 if a held-out run misses a target");
  c->add_option("runs", o->runs, "run files (HDF5 with /summary), at two or more holdups")
      ->required();
  c->add_option("--train-holdups", o->train_holdups,
                "holdups H/D whose runs calibrate the closures (comma separated)")
      ->required()
      ->delimiter(',');
  c->add_option("-o,--output", o->out_dir,
                "directory for the calibration files, validate.md and validate.json")
      ->required();
  c->add_option("--model", o->model, "lumped (default) or transverse for V_L, V_b, mu_b")
      ->check(CLI::IsMember({"lumped", "transverse"}));
  c->add_flag("--one-way", o->one_way, "only the given split, not also its reverse");
  c->add_option("--wall-load", o->wall_load,
                "how the wall-load closure is calibrated: direct, moment or expansion (as "
                "calibrate closures)")
      ->check(CLI::IsMember({"direct", "moment", "expansion"}));
  c->add_option("--wall-velocity", o->wall_velocity,
                "the side-wall velocity closure: linear (default) or saturating (as calibrate "
                "closures; used by the lumped model)")
      ->check(CLI::IsMember({"linear", "saturating"}));
  c->add_option("--tol-vl", o->tol_vl, "target for V_L (relative, default 0.10)");
  c->add_option("--tol-boundary", o->tol_boundary, "target for V_b and V_w (default 0.15)");
  c->add_option("--tol-profile", o->tol_profile,
                "target for the RMS error of v_x(y) relative to the DEM's (default 0.15)");
  c->add_option("--tol-spin-up", o->tol_spin_up,
                "target for the times to 50 % and 90 % of the steady V_L from rest (default 0.20)");
  c->add_option("--onset-tolerance", o->onset_deg,
                "how far (deg) the model's onset angle may lie outside the DEM's bracket "
                "(default 1)");
  c->add_flag("--json", o->json, "print JSON (also written to validate.json)");
  c->callback([o] { run_validate(*o); });
}

} // namespace chute::cli
