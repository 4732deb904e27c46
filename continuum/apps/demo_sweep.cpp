// `chute demo --sweep` (and `--quick`, its cut for the tests): the whole pipeline on a small
// sweep of short DEM runs (the embedded grid scenes/demo/demo_grid.toml over
// scenes/demo/demo_base.toml), then the calibration of the closures (`chute calibrate closures`),
// the reduced model's predictions, the fit-and-compare suite (`chute compare`) and the paper's
// figures (notebooks executed with nbconvert). Plain `chute demo` (demo_commands.cpp) does the
// same on the committed dataset instead.
//
// Orchestration only: every number comes from the sweep, calibration and continuum libraries or
// from the same executable run as a child process (calibrate, compare), so the demo computes
// nothing that those commands do not.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "chute/common/error.hpp"
#include "chute/continuum/calibration.hpp"
#include "chute/continuum/compare.hpp"
#include "chute/continuum/grid.hpp"
#include "chute/continuum/lumped.hpp"
#include "chute/dem/contact/coefficients.hpp"
#include "chute/dem/scene.hpp"
#include "chute/runfile/summary.hpp"
#include "chute/sweep/sweep.hpp"
#include "demo_scene_text.hpp" // generated from scenes/demo/*.toml (top-level CMakeLists.txt)
#include "demo_support.hpp"

namespace chute::cli::demo {
namespace {
using Clock = std::chrono::steady_clock;

// The quick variant (tests): the demo's base cut to 5 time units, two angles at H = 2. Applied
// with the scene parser's overrides, exactly as `chute dem run --set key=value` would.
const std::vector<std::string> kQuickOverrides = {"run.max_duration=5", "run.average_window=2",
                                                  "run.steady_window=2",
                                                  "run.checkpoint_interval=0", "geometry.holdup=2"};
constexpr const char* kQuickGrid =
    R"(# The sweep of `chute demo --quick` (a test of the pipeline, not of the physics): two runs of
# 5 time units of demo_quick_base.toml, the demo's base scene with run.max_duration = 5.
name = "demo_quick"
base = "demo_quick_base.toml"

[vary]
"geometry.angle_deg" = [20, 26]
)";

// The paper's figures the demo draws (notebooks/<name>.ipynb, each writes <name>_*.png).
const std::vector<std::string> kNotebooks = {"paper_friction", "paper_scaling", "paper_profiles"};

constexpr const char* kRealThing =
    "  The real thing: `chute demo` without --sweep/--quick runs the same pipeline on the\n"
    "  committed dataset (data/dem/: steady runs at the paper's geometry). To make more runs\n"
    "  (hours to days of CPU each; use a cluster, see docs/sweeps.md):\n"
    "    chute sweep run scenes/sweeps/example_grid.toml --workers 2 --threads 8   # the paper's "
    "(H, theta) map\n"
    "    chute dem run scenes/dataset/H4_theta25.toml -o H4_theta25.h5             # or one "
    "dataset scene\n"
    "    chute calibrate closures scenes/sweeps/example_grid.sweep/runs/*.h5 -o calibration.toml\n"
    "    chute compare --calib calibration.toml scenes/sweeps/example_grid.sweep/runs/*.h5\n";

// ---------------------------------------------------------------- the demo's files
struct Layout {
  fs::path dir, grid, base, sweep, calibration, calibrate_log, compare_json, compare_log,
      predict_json, predict_txt, figures, notebooks;
};

Layout layout(const SweepDemoOptions& o) {
  Layout l;
  l.dir = fs::path(o.out);
  const std::string stem = o.quick ? "demo_quick" : "demo";
  l.grid = l.dir / (stem + "_grid.toml");
  l.base = l.dir / (stem + "_base.toml");
  l.sweep = l.dir / (o.quick ? "sweep_quick" : "sweep");
  l.calibration = l.dir / "calibration.toml";
  l.calibrate_log = l.dir / "calibrate.log";
  l.compare_json = l.dir / "compare.json";
  l.compare_log = l.dir / "compare.log";
  l.predict_json = l.dir / "predict_grid.json";
  l.predict_txt = l.dir / "predict_grid.txt";
  l.figures = l.dir / "figures";
  l.notebooks = l.dir / "notebooks";
  return l;
}

std::string quick_base_text() {
  const dem::Scene s = dem::parse_scene(kDemoBaseSceneText, "demo_base.toml", kQuickOverrides);
  std::string head =
      "# The base scene of `chute demo --quick`: the demo's (demo_base.toml, read its "
      "header) with\n#";
  for (const auto& o : kQuickOverrides) head += " " + o;
  return head +
         "\n# (a test of the pipeline: 5 time units are not a flow). Every key is listed.\n\n" +
         s.toml_text;
}

// ---------------------------------------------------------------- 1. what the demo will do
void print_intro(const SweepDemoOptions& o, const Layout& l) {
  std::cout << "chute demo " << (o.quick ? "--quick" : "--sweep")
            << ": the whole pipeline on a SMALL, SHORT sweep, in minutes on one core.\n"
            << "  (Plain `chute demo` runs it on the committed dataset of real, steady runs.)\n\n"
            << "  What it does: " << (o.quick ? "2" : "8")
            << " DEM runs (chute sweep), then calibration of the closures (chute calibrate\n"
            << "  closures), predictions of the reduced model (chute predict), the fit-and-compare "
               "suite\n"
            << "  (chute compare) and the paper's figures as PNG (notebooks, nbconvert), all into "
            << l.dir.string() << "/.\n\n"
            << "  THESE RUNS ARE SHORT AND SMALL. A narrow periodic chute (L = 10, W = 10 D, a few "
               "hundred\n"
            << "  grains; the paper: L = 20, W = 68, ~10^4), contact stiffness softened tenfold "
               "(k_n = 2e4),\n"
            << "  started from rest and run for "
            << (o.quick ? "5 time units (--quick: a test of the pipeline)"
                        : "at most 60 time units (the paper: ~10^3, until steady)")
            << ", averaged over the\n"
            << "  last " << (o.quick ? "2" : "10")
            << ". Many of these flows are NOT steady yet; the steady-state test is loose (5 %\n"
            << "  drift over " << (o.quick ? "2" : "10")
            << " time units; real runs: 1 % over 100-300). Calibration and comparison use\n"
            << "  only the runs that pass it. Every number below is illustrative only.\n\n"
            << kRealThing;
}

struct Plan {
  std::size_t runs = 0, grains = 0;
  double particle_steps = 0; ///< upper bound: every run to its cap
  std::vector<double> holdups, angles_deg;
  double width = continuum::kNaN;
};

Plan make_plan(const sweep::Grid& grid) {
  Plan p;
  std::set<double> hs, ts;
  for (const auto& r : sweep::expand(grid)) {
    const dem::Scene& s = r.scene;
    const double t = s.mode == "until_steady" ? s.max_duration : s.duration;
    const double dt = dem::derive_contacts(s).dt;
    ++p.runs;
    p.grains += s.grain_count();
    p.particle_steps += double(s.grain_count()) * std::ceil(t / dt);
    hs.insert(s.holdup);
    ts.insert(s.angle_deg());
    p.width = s.has_side_walls() ? s.width : continuum::kNaN;
  }
  p.holdups.assign(hs.begin(), hs.end());
  p.angles_deg.assign(ts.begin(), ts.end());
  return p;
}

void print_plan(const Plan& p, int workers) {
  // One core does ~1e7 particle-steps/s on these small systems (docs/performance.md; the
  // demo's runs measured 1.0e7-2e7 on a free core of the build VM); a slower or busy core half
  // that. Runs that pass the steady test stop earlier, so this is an upper bound.
  const double par = std::max(1, std::min<int>(workers, static_cast<int>(p.runs)));
  const double fast = p.particle_steps / 1e7 / par, slow = p.particle_steps / 5e6 / par;
  std::cout << "\n  The sweep: " << p.runs << " runs, " << p.grains << " grains in all, at most "
            << fmt("%.2g", p.particle_steps) << " particle-steps. Time: about "
            << (seconds_text(fast) == seconds_text(slow)
                    ? seconds_text(slow)
                    : seconds_text(fast) + " to " + seconds_text(slow))
            << " of DEM with " << par << " worker" << (par > 1 ? "s" : "")
            << "\n  (at 1e7 to 5e6 particle-steps/s per "
            << "core), plus about half a minute for calibration, model and figures.\n"
            << "  Resumable: stop it (Ctrl-C) and rerun the same command; finished runs are "
               "reused.\n";
}

// ---------------------------------------------------------------- 4. prediction and compare
struct CompareOutcome {
  int passed = 0, failed = 0, skipped = 0;
};

void predict(const Layout& l, const Plan& p, const continuum::Calibration& calib) {
  continuum::GridRequest req;
  req.holdups = p.holdups;
  const double lo = std::floor(p.angles_deg.front()) - 6, hi = std::ceil(p.angles_deg.back()) + 14;
  for (double a = lo; a <= hi + 1e-9; a += 2) req.angles_deg.push_back(a);
  req.width = p.width;
  const bool fitted = calib.source != "paper";
  std::cout << "  the reduced model (lumped) over the demo's holdups, W = "
            << (std::isfinite(p.width) ? fmt("%g", p.width) : std::string("periodic")) << ", with "
            << (fitted ? calib.source : std::string("the paper's constants"))
            << " (table: " << l.predict_txt.string() << ", JSON: " << l.predict_json.string()
            << "):\n";
  predict_map(calib, req, l.predict_json, l.predict_txt);
  if (fitted) {
    std::cout << "  and with the paper's constants:\n";
    predict_map(continuum::paper_calibration(), req, {}, {});
  }
}

CompareOutcome compare(const Layout& l, const std::string& spec,
                       const std::vector<std::string>& run_files,
                       const std::vector<std::string>& run_ids, std::vector<std::string>& broken) {
  compare_child(spec, run_files, l.compare_json, l.compare_log, broken); // the suite itself

  // The table: the same comparison through the library (compare_run), and the lumped model's
  // prediction for every run, steady or not, next to the DEM; with a fitted calibration, the
  // paper's constants too (short runs calibrate poorly: the two side by side show how much).
  const continuum::Calibration calib = continuum::load_calibration(spec);
  const bool fitted = spec != "paper";
  const continuum::Calibration paper = continuum::paper_calibration();
  continuum::CompareOptions opt;
  CompareOutcome out;
  int paper_passed = 0, paper_failed = 0;
  const auto model_cells = [](const continuum::Prediction& m, double dem) {
    char b[40];
    if (m.status != continuum::Status::steady)
      std::snprintf(b, sizeof b, "%8.8s %6s", continuum::to_string(m.status), "-");
    else if (std::isfinite(dem) && dem != 0)
      std::snprintf(b, sizeof b, "%8.3g %+5.0f%%", m.V_L, 100.0 * (m.V_L - dem) / dem);
    else
      std::snprintf(b, sizeof b, "%8.3g %6s", m.V_L, "-");
    return std::string(b);
  };
  std::printf("  %-28s %3s %5s  %-10s %16s %15s%s  %5s  %s\n", "run", "H", "theta", "DEM state",
              "V_L DEM      ", fitted ? "model (calib.)" : "model (paper)",
              fitted ? "   model (paper)" : "", "mu_b", "compare");
  for (std::size_t i = 0; i < run_files.size(); ++i) {
    const runfile::RunSummary s = runfile::read_run_summary(run_files[i]);
    const continuum::RunComparison r = continuum::compare_run(calib, s, opt);
    const continuum::Scene sc{s.holdup, continuum::rad(s.angle_deg), s.width};
    const double vl = s.has("V_L") ? s.value("V_L") : continuum::kNaN;
    const double mub = s.has("mu_b") ? s.value("mu_b") : continuum::kNaN;
    const std::string cells = model_cells(continuum::predict_lumped(calib, sc, {}), vl);
    std::string paper_cells;
    if (fitted) {
      paper_cells = "  " + model_cells(continuum::predict_lumped(paper, sc, {}), vl);
      const auto rp = continuum::compare_run(paper, s, opt);
      paper_passed += rp.outcome == "pass";
      paper_failed += rp.outcome == "fail";
    }
    if (r.outcome == "pass")
      ++out.passed;
    else if (r.outcome == "fail")
      ++out.failed;
    else
      ++out.skipped;
    std::string verdict = r.outcome;
    if (r.outcome == "fail") {
      // Which metrics miss (compare.json has the numbers).
      std::string keys;
      for (const auto& m : r.metrics)
        if (!m.pass) keys += (keys.empty() ? " (" : ", ") + m.key;
      verdict += keys.empty() ? ": " + r.reason : keys + ")";
    }
    const std::string state = s.steady ? "steady" : s.state == "tripped" ? "tripped" : "not steady";
    std::printf("  %-28s %3g %5g  %-10s %7.3g +- %-6.2g %s%s  %5.3f  %s\n", run_ids[i].c_str(),
                s.holdup, s.angle_deg, state.c_str(), vl, s.stderr_of("V_L"), cells.c_str(),
                paper_cells.c_str(), mub, verdict.c_str());
  }
  std::cout << "  V_L in sqrt(gD), model: the lumped model (its V_L and (model - DEM)/DEM); "
               "compare: `chute compare`\n"
            << "  with " << (fitted ? spec : std::string("the paper's constants")) << ", tolerance "
            << opt.tolerance * 100
            << " % on V_L, V_b, mu_b and vx(y), steady runs only: " << out.passed << " passed, "
            << out.failed << " failed, " << out.skipped << " skipped (not steady)\n";
  if (fitted)
    std::cout << "  (with the paper's constants instead: " << paper_passed << " passed, "
              << paper_failed << " failed)\n";
  std::cout << "  Written to " << l.compare_json.string() << ". `chute compare` alone would exit "
            << (out.failed > 0 || out.passed == 0 ? 1 : 0)
            << " here; the demo reports it and goes on.\n";
  return out;
}

// ---------------------------------------------------------------- the demo
} // namespace

void run_sweep_demo(const SweepDemoOptions& o) {
  const auto t0 = Clock::now();
  if (o.workers < 1 || o.workers > 1024)
    throw InputError(out_of_range_message("--workers", std::to_string(o.workers), "[1, 1024]"));
  if (o.out.empty()) throw InputError("--out is empty; give a directory");
  const Layout l = layout(o);
  print_intro(o, l);
  const int steps = 5;
  std::vector<std::string> broken; // steps of the pipeline that broke (exit 1 at the end)

  heading(1, steps, "the scene files");
  std::error_code ec;
  fs::create_directories(l.dir, ec);
  if (ec || !fs::is_directory(l.dir))
    throw InputError("--out " + o.out + ": cannot create the directory (" + ec.message() + ")");
  const bool edited = place_file(l.base, o.quick ? quick_base_text() : kDemoBaseSceneText) |
                      place_file(l.grid, o.quick ? kQuickGrid : kDemoGridText);
  const sweep::Grid grid = sweep::load_grid_file(l.grid.string());
  const Plan plan = make_plan(grid);
  print_plan(plan, o.workers);

  heading(2, steps,
          "the DEM sweep (chute sweep run " + l.grid.string() + " --out " + l.sweep.string() + ")");
  sweep::SweepOptions so;
  so.grid_path = l.grid.string();
  so.out_dir = l.sweep.string();
  so.workers = o.workers;
  so.threads = 1;
  so.force = edited; // an edited grid or base: changed runs start again, the others are kept
  const auto ts = Clock::now();
  const sweep::SweepResult sr = sweep::run_sweep(so);
  const double sweep_s = std::chrono::duration<double>(Clock::now() - ts).count();
  if (sr.exit_code >= 128) {
    std::cerr << "chute demo: stopped; rerun the same command to resume (finished runs are "
                 "kept)\n";
    std::exit(sr.exit_code);
  }
  const sweep::SweepView view = sweep::inspect_sweep(l.sweep);
  std::vector<std::string> files, ids;
  std::size_t steady = 0;
  for (const auto& r : view.runs) {
    if (r.status != sweep::RunStatus::Done || !r.summary) continue;
    files.push_back(view.paths.run_file(r.combination.id).string());
    ids.push_back(r.combination.id);
    steady += r.summary->steady ? 1 : 0;
  }
  std::cout << "  " << files.size() << " of " << view.runs.size() << " runs done (" << steady
            << " steady by the demo's loose test), " << seconds_text(sweep_s) << "; index "
            << view.paths.index_csv().string() << "\n";
  for (const auto& f : sr.failed) std::cout << "  FAILED: " << f << "\n";
  if (!sr.failed.empty())
    broken.push_back(std::to_string(sr.failed.size()) + " DEM run(s) failed (see their logs in " +
                     view.paths.runs().string() + ")");
  if (files.empty()) throw RunError("no run of the demo's sweep finished: nothing to go on with");

  heading(3, steps, "calibration (chute calibrate closures)");
  const CalibrationOutcome cal = calibrate(l.calibration, l.calibrate_log, files, broken);

  heading(4, steps, "prediction and fit-and-compare (chute predict, chute compare)");
  predict(l, plan, continuum::load_calibration(cal.spec));
  std::cout << "\n";
  const CompareOutcome cmp = compare(l, cal.spec, files, ids, broken);

  heading(5, steps, "figures (the paper's notebooks, nbconvert)");
  std::string skipped;
  NotebookRun nr;
  nr.names = kNotebooks;
  nr.figures = l.figures;
  nr.executed = l.notebooks;
  nr.env = {"CHUTE_INDEX=" + fs::absolute(l.sweep / "index.csv").string(),
            "CHUTE_FIGURES=" + fs::absolute(l.figures).string()};
  if (cal.calibrated) nr.env.push_back("CHUTE_CALIBRATION=" + fs::absolute(l.calibration).string());
  const auto pngs = figures(nr, broken, skipped);
  if (!skipped.empty()) std::cout << "  " << skipped << "\n";

  const double wall = std::chrono::duration<double>(Clock::now() - t0).count();
  const auto row = [](const std::string& files, const std::string& what) {
    std::printf("    %-40s %s\n", files.c_str(), what.c_str());
  };
  std::cout << "\n== summary " << std::string(66, '=') << "\n  " << l.dir.string() << "/\n";
  row(l.grid.filename().string() + ", " + l.base.filename().string(),
      "the sweep's grid and base scene (edit, rerun)");
  row(l.sweep.filename().string() + "/index.csv, index.h5, runs/",
      std::to_string(files.size()) + " DEM runs (" + std::to_string(steady) +
          " steady) and their index");
  row("calibration.toml, calibrate.log", cal.summary);
  row("predict_grid.txt, predict_grid.json", "the reduced model's phase map");
  row("compare.json, compare.log", std::to_string(cmp.passed) + " passed, " +
                                       std::to_string(cmp.failed) + " failed, " +
                                       std::to_string(cmp.skipped) + " skipped (not steady)");
  if (!pngs.empty())
    row("figures/*.png, notebooks/",
        std::to_string(pngs.size()) + " figures (PNG) and the executed notebooks");
  else
    row("(no figures)", skipped.empty() ? "see above" : skipped);
  std::cout << std::flush;
  std::cout << "  wall time " << seconds_text(wall) << " (DEM sweep " << seconds_text(sweep_s)
            << ", workers " << o.workers << ")\n\n"
            << "  Remember: short, small runs; the numbers are illustrative only.\n"
            << kRealThing;
  if (!broken.empty()) {
    std::string list;
    for (const auto& b : broken) list += "\n  " + b;
    throw RunError("the demo's pipeline broke:" + list);
  }
}

} // namespace chute::cli::demo
