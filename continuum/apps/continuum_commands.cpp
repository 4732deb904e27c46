// `chute predict ...` and `chute compare ...`: parse, validate, call the continuum library, print
// text or --json. No physics here (continuum/src does it).
#include <cmath>
#include <iostream>
#include <memory>
#include <sstream>

#include "chute/cli/registry.hpp"
#include "chute/common/error.hpp"
#include "chute/continuum/calibration.hpp"
#include "chute/continuum/compare.hpp"
#include "chute/continuum/grid.hpp"
#include "chute/continuum/lumped.hpp"
#include "chute/continuum/transverse.hpp"
#include "chute/runfile/summary.hpp"

namespace chute::cli {
namespace {
namespace cm = chute::continuum;

std::string num(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

double parse_width(const std::string& text) {
  if (text == "periodic") return cm::kNaN;
  size_t used = 0;
  double w = 0;
  try {
    w = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != text.size() || !(w > 0.0) || !std::isfinite(w))
    throw InputError(out_of_range_message("--width", text, "a width > 0 (in D) or 'periodic'"));
  return w;
}

void check_tolerances(double rtol, double atol) {
  if (!(rtol > 0 && rtol < 1))
    throw InputError(out_of_range_message("--rtol", num(rtol), "(0, 1)"));
  if (!(atol > 0 && std::isfinite(atol)))
    throw InputError(out_of_range_message("--atol", num(atol), "(0, inf)"));
}

void print_text(std::ostream& os, const cm::Prediction& p) {
  auto line = [&](const char* k, double v) {
    os << "  " << k << " = " << cm::json_number(v) << "\n";
  };
  os << "model " << p.model << ": H = " << p.scene.holdup << ", theta = " << cm::deg(p.scene.theta)
     << " deg, W = " << (p.scene.has_walls() ? num(p.scene.width) : std::string("periodic"))
     << "\n  status = " << cm::to_string(p.status) << "\n";
  line("V_L", p.V_L);
  line("V_b", p.V_b);
  line("V_w", p.V_w);
  line("Fr_b", p.Fr_b);
  line("Fr_w", p.Fr_w);
  line("mu_b", p.mu_b);
  line("mu_w", p.mu_w);
  line("lambda", p.lambda);
  line("relaxation_time", p.relaxation_time);
  line("balance_residual", p.balance_residual);
  if (p.status == cm::Status::runaway) line("limiting_angle_deg", cm::deg(p.limiting_angle));
  if (p.model == "lumped" && p.status == cm::Status::steady) {
    line("V_L_cvode", p.V_L_cvode);
    line("V_L_kinsol", p.V_L_kinsol);
  }
  for (const auto& n : p.notes) os << "  note: " << n << "\n";
}

void add_predict(CLI::App& app) {
  struct Opts {
    std::string calib, width = "68", model = "lumped", holdup_grid, angle_grid;
    double holdup = cm::kNaN, angle_deg = cm::kNaN, rtol = cm::kNaN, atol = cm::kNaN;
    double start_velocity = 0.0;
    int cells = 64;
    bool json = false, bench = false, from_rest = false;
  };
  auto o = std::make_shared<Opts>();
  auto* c = app.add_subcommand(
      "predict", "Predict the steady flow (V_L, V_b, V_w, Fr, mu, lambda) or its absence "
                 "(runaway, arrested) with the reduced model");
  c->add_option("--calib", o->calib,
                "calibration file (TOML) or 'paper' for the paper's constants");
  c->add_option("--holdup", o->holdup, "particle holdup H [D], > 0");
  c->add_option("--angle-deg", o->angle_deg, "inclination theta [deg], in (-90, 90)");
  c->add_option("--width", o->width, "gap between the side walls W [D] or 'periodic' (default 68)");
  c->add_option("--model", o->model, "lumped (default) or transverse")
      ->check(CLI::IsMember({"lumped", "transverse"}));
  c->add_option("--holdup-grid", o->holdup_grid, "grid form: holdups a:b:n");
  c->add_option("--angle-grid-deg", o->angle_grid, "grid form: angles a:b:n [deg]");
  c->add_option("--cells", o->cells, "transverse model: cells across the width (default 64)");
  c->add_option("--rtol", o->rtol,
                "CVODE relative tolerance (default 1e-9 lumped, 1e-6 transverse)");
  c->add_option("--atol", o->atol,
                "CVODE absolute tolerance (default 1e-11 lumped, 1e-9 transverse)");
  c->add_option("--start-velocity", o->start_velocity,
                "lumped: initial V_L (default 0: from rest)");
  c->add_flag("--from-rest", o->from_rest, "transverse: start from rest, not the lumped state");
  c->add_flag("--json", o->json, "print JSON");
  c->add_flag("--bench", o->bench, "accuracy-vs-cost benchmark tables")->group(""); // hidden
  c->callback([o] {
    if (o->bench) {
      cm::run_benchmarks(std::cout, cm::load_calibration(o->calib.empty() ? "paper" : o->calib));
      return;
    }
    if (o->calib.empty()) throw InputError("--calib is required (a calibration file, or 'paper')");
    const cm::Calibration calib = cm::load_calibration(o->calib);
    const double width = parse_width(o->width);
    cm::LumpedOptions lo;
    cm::TransverseOptions to;
    if (!std::isnan(o->rtol) || !std::isnan(o->atol)) {
      const double rtol =
          std::isnan(o->rtol) ? (o->model == "lumped" ? lo.rtol : to.rtol) : o->rtol;
      const double atol = std::isnan(o->atol) ? rtol * 1e-3 : o->atol;
      check_tolerances(rtol, atol);
      lo.rtol = to.rtol = rtol;
      lo.atol = to.atol = atol;
    }
    if (!(o->start_velocity >= 0 && std::isfinite(o->start_velocity)))
      throw InputError(
          out_of_range_message("--start-velocity", num(o->start_velocity), "[0, inf)"));
    lo.start_velocity = o->start_velocity;
    if (!(o->cells >= 2 && o->cells <= 100000))
      throw InputError(out_of_range_message("--cells", std::to_string(o->cells), "[2, 100000]"));
    to.cells = o->cells;
    to.start_from_lumped = !o->from_rest;

    const bool grid = !o->holdup_grid.empty() || !o->angle_grid.empty();
    if (grid) {
      if (o->holdup_grid.empty() || o->angle_grid.empty())
        throw InputError("the grid form needs both --holdup-grid a:b:n and --angle-grid-deg a:b:n");
      if (!std::isnan(o->holdup) || !std::isnan(o->angle_deg))
        throw InputError("give either --holdup/--angle-deg or the grid options, not both");
      cm::GridRequest req;
      req.holdups = cm::parse_range("--holdup-grid", o->holdup_grid);
      req.angles_deg = cm::parse_range("--angle-grid-deg", o->angle_grid);
      req.width = width;
      req.model = o->model;
      req.lumped = lo;
      req.transverse = to;
      for (double h : req.holdups)
        if (!(h > 0.0))
          throw InputError(out_of_range_message("--holdup-grid value", num(h), "(0, 1e6]"));
      for (double a : req.angles_deg)
        if (!(std::abs(a) < 90.0))
          throw InputError(out_of_range_message("--angle-grid-deg value", num(a), "(-90, 90) deg"));
      for (double h : req.holdups) cm::validate({h, 0.0, width});
      const cm::GridResult res = cm::predict_grid(calib, req);
      if (o->json) {
        cm::write_grid_json(std::cout, calib, req, res);
      } else {
        cm::print_grid_table(std::cout, req, res);
        std::cout << "\n";
        cm::print_phase_map(std::cout, req, res);
        for (const auto& n : calib.notes) std::cout << "note: " << n << "\n";
      }
      return;
    }
    if (std::isnan(o->holdup)) throw InputError("--holdup is required (or use --holdup-grid)");
    if (std::isnan(o->angle_deg))
      throw InputError("--angle-deg is required (or use --angle-grid-deg)");
    if (!(std::abs(o->angle_deg) < 90.0))
      throw InputError(out_of_range_message("--angle-deg", num(o->angle_deg), "(-90, 90) deg"));
    if (!(o->holdup > 0.0))
      throw InputError(out_of_range_message("--holdup", num(o->holdup), "(0, 1e6] (in D)"));
    const cm::Scene scene{o->holdup, cm::rad(o->angle_deg), width};
    cm::validate(scene);
    cm::Prediction p = o->model == "transverse" ? cm::predict_transverse(calib, scene, to, lo)
                                                : cm::predict_lumped(calib, scene, lo);
    if (o->width == "68" && scene.has_walls())
      p.notes.emplace_back("width: default W = 68 D (the paper's)");
    if (o->json) {
      cm::write_json(std::cout, p);
      std::cout << "\n";
    } else {
      print_text(std::cout, p);
    }
  });
}

void add_compare(CLI::App& app) {
  struct Opts {
    std::string calib, model = "lumped";
    std::vector<std::string> runs;
    double tolerance = 0.25;
    bool json = false, include_unsteady = false, spin_up = false;
  };
  auto o = std::make_shared<Opts>();
  auto* c = app.add_subcommand(
      "compare", "Fit-and-compare suite: DEM run summaries vs model predictions (V_L, V_b, mu_b, "
                 "vx(y)); exit 1 if any run fails the tolerance");
  c->add_option("--calib", o->calib, "calibration file (TOML) or 'paper'")->required();
  c->add_option("runs", o->runs, "run files (HDF5 with /summary)")->required();
  c->add_option("--tolerance", o->tolerance, "relative tolerance for a pass (default 0.25)");
  c->add_option("--model", o->model, "lumped (default) or transverse for V_L, V_b, mu_b")
      ->check(CLI::IsMember({"lumped", "transverse"}));
  c->add_flag("--json", o->json, "print JSON");
  c->add_flag("--include-unsteady", o->include_unsteady,
              "also compare finished runs that never became steady (marked as such)");
  c->add_flag("--spin-up", o->spin_up,
              "also compare the spin-up from rest: t50, t90 of V_L(t), lumped model vs the run");
  c->callback([o] {
    if (!(o->tolerance > 0.0 && std::isfinite(o->tolerance)))
      throw InputError(out_of_range_message("--tolerance", num(o->tolerance), "(0, inf)"));
    const cm::Calibration calib = cm::load_calibration(o->calib);
    cm::CompareOptions opt;
    opt.tolerance = o->tolerance;
    opt.model = o->model;
    opt.include_unsteady = o->include_unsteady;
    opt.spin_up = o->spin_up;
    std::vector<cm::RunComparison> all;
    for (const auto& path : o->runs) {
      runfile::SpinUpSeries series;
      if (o->spin_up) series = runfile::read_spin_up_series(path);
      all.push_back(cm::compare_run(calib, runfile::read_run_summary(path), opt,
                                    o->spin_up ? &series : nullptr));
    }
    int passed = 0, failed = 0, skipped = 0;
    for (const auto& r : all) {
      if (r.outcome == "pass")
        ++passed;
      else if (r.outcome == "fail")
        ++failed;
      else
        ++skipped;
    }
    if (o->json) {
      std::cout << "{\n  \"calibration\": " << cm::json_string(calib.source)
                << ",\n  \"model\": " << cm::json_string(o->model)
                << ",\n  \"tolerance\": " << cm::json_number(o->tolerance) << ",\n  \"runs\": [\n";
      for (size_t i = 0; i < all.size(); ++i) {
        const auto& r = all[i];
        std::cout << "    {\"path\": " << cm::json_string(r.path)
                  << ", \"outcome\": " << cm::json_string(r.outcome)
                  << ", \"reason\": " << cm::json_string(r.reason)
                  << ", \"holdup\": " << cm::json_number(r.holdup)
                  << ", \"angle_deg\": " << cm::json_number(r.angle_deg)
                  << ", \"model_status\": " << cm::json_string(r.model_status)
                  << ", \"metrics\": {";
        for (size_t k = 0; k < r.metrics.size(); ++k) {
          const auto& m = r.metrics[k];
          std::cout << (k ? ", " : "") << cm::json_string(m.key)
                    << ": {\"dem\": " << cm::json_number(m.dem)
                    << ", \"dem_stderr\": " << cm::json_number(m.dem_stderr)
                    << ", \"model\": " << cm::json_number(m.model)
                    << ", \"rel_error\": " << cm::json_number(m.rel_error)
                    << ", \"pass\": " << (m.pass ? "true" : "false") << "}";
        }
        std::cout << "}, \"notes\": [";
        for (size_t k = 0; k < r.notes.size(); ++k)
          std::cout << (k ? ", " : "") << cm::json_string(r.notes[k]);
        std::cout << "]}" << (i + 1 < all.size() ? ",\n" : "\n");
      }
      std::cout << "  ],\n  \"summary\": {\"runs\": " << all.size()
                << ", \"compared\": " << passed + failed << ", \"passed\": " << passed
                << ", \"failed\": " << failed << ", \"skipped\": " << skipped << "}\n}\n";
    } else {
      std::cout << "compare: calibration " << calib.source << ", model " << o->model
                << ", tolerance " << o->tolerance * 100 << " %\n";
      for (const auto& r : all) {
        std::cout << r.outcome << "  " << r.path << "  (H " << cm::json_number(r.holdup)
                  << ", theta " << cm::json_number(r.angle_deg) << " deg)";
        if (!r.reason.empty()) std::cout << ": " << r.reason;
        std::cout << "\n";
        for (const auto& n : r.notes) std::cout << "    note: " << n << "\n";
        for (const auto& m : r.metrics)
          std::cout << "    " << m.key << ": DEM " << cm::json_number(m.dem) << " +- "
                    << cm::json_number(m.dem_stderr) << ", model " << cm::json_number(m.model)
                    << ", rel. error " << cm::json_number(m.rel_error) << (m.pass ? " ok" : " FAIL")
                    << "\n";
      }
      std::cout << "summary: " << all.size() << " runs, " << passed + failed << " compared, "
                << passed << " passed, " << failed << " failed, " << skipped << " skipped\n";
    }
    if (failed > 0)
      throw RunError("compare: " + std::to_string(failed) + " of " +
                     std::to_string(passed + failed) + " compared runs fail at tolerance " +
                     num(o->tolerance));
    if (passed + failed == 0)
      throw RunError("compare: no steady run to compare among " + std::to_string(all.size()) +
                     " files");
  });
}

} // namespace

void add_continuum_commands(CLI::App& app) {
  add_predict(app);
  add_compare(app);
}

} // namespace chute::cli
