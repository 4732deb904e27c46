// `chute demo`: the README's first command. A small sweep of short DEM runs (the embedded grid
// scenes/demo/demo_grid.toml over scenes/demo/demo_base.toml), then the calibration of the
// closures (`chute calibrate closures`), the reduced model's predictions, the fit-and-compare
// suite (`chute compare`) and the paper's figures (notebooks executed with nbconvert).
//
// Orchestration only: every number comes from the sweep, calibration and continuum libraries or
// from the same executable run as a child process (calibrate, compare), so the demo computes
// nothing that those commands do not. Exit codes: 0 when the pipeline ran (whatever the fits and
// the tolerance say: the demo reports them), 1 when a step of the pipeline broke (no run
// finished, a child crashed, a notebook failed), 2 bad usage, 128 + signal when stopped (rerun
// to resume).
//
// It drives every part, so it sits with the pipeline's last stage; like every apps/ file it is
// compiled into the executable only, never into a part's library.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#ifndef TOML_ASSERT
#define TOML_ASSERT(expr) static_cast<void>(0) // see dem/src/scene.cpp
#endif
#include <toml++/toml.h>

#include "chute/calibration/fits.hpp"
#include "chute/calibration/output.hpp"
#include "chute/cli/registry.hpp"
#include "chute/common/error.hpp"
#include "chute/common/json.hpp"
#include "chute/continuum/calibration.hpp"
#include "chute/continuum/compare.hpp"
#include "chute/continuum/grid.hpp"
#include "chute/continuum/lumped.hpp"
#include "chute/dem/contact/coefficients.hpp"
#include "chute/dem/scene.hpp"
#include "chute/process/child.hpp"
#include "chute/runfile/summary.hpp"
#include "chute/sweep/sweep.hpp"
#include "demo_scene_text.hpp" // generated from scenes/demo/*.toml (top-level CMakeLists.txt)

#ifndef CHUTE_SOURCE_DIR
#define CHUTE_SOURCE_DIR ""
#endif

namespace chute::cli {
namespace {
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

struct DemoOptions {
  std::string out = "chute_demo";
  int workers = 1;
  bool quick = false;
};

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
    "  The real thing (hours to days of CPU per run; use a cluster, see docs/sweeps.md):\n"
    "    chute sweep run scenes/sweeps/example_grid.toml --workers 2 --threads 8   # the paper's "
    "(H, theta) map\n"
    "    chute dem run scenes/dataset/H4_theta25.toml -o H4_theta25.h5             # or one "
    "dataset scene\n"
    "    chute calibrate closures scenes/sweeps/example_grid.sweep/runs/*.h5 -o calibration.toml\n"
    "    chute compare --calib calibration.toml scenes/sweeps/example_grid.sweep/runs/*.h5\n";

// ---------------------------------------------------------------- small helpers
std::string fmt(const char* f, double v) {
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

std::string seconds_text(double s) {
  if (s < 90) return fmt("%.0f s", s);
  return fmt("%.1f min", s / 60.0);
}

std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

void write_text(const fs::path& p, const std::string& text) {
  const fs::path tmp = p.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary);
    out << text;
    if (!out) throw InputError("cannot write '" + p.string() + "'");
  }
  fs::rename(tmp, p);
}

/// Puts the demo's version of a file in place unless one is there. Returns true when the file
/// there differs from the demo's (the user edited it: it is used as it is).
bool place_file(const fs::path& path, const std::string& text) {
  std::error_code ec;
  if (!fs::exists(path, ec)) {
    write_text(path, text);
    std::cout << "  wrote " << path.string() << "\n";
    return false;
  }
  if (read_text(path) == text) {
    std::cout << "  kept  " << path.string() << " (the demo's, unchanged)\n";
    return false;
  }
  std::cout << "  using " << path.string()
            << " AS EDITED (it differs from the demo's; delete it to get the default back)\n";
  return true;
}

/// The environment of this process, less `drop` (names), plus `add` (NAME=value).
std::vector<std::string> environment(const std::vector<std::string>& drop,
                                     const std::vector<std::string>& add) {
  std::vector<std::string> env;
  for (const std::string& v : process::environment()) {
    const std::string name = v.substr(0, v.find('='));
    if (std::find(drop.begin(), drop.end(), name) == drop.end()) env.push_back(v);
  }
  env.insert(env.end(), add.begin(), add.end());
  return env;
}

/// A child process: `program args...`, stdin from /dev/null, stdout to `out`, stderr to `err`
/// (or to `out` when `err` is empty), both truncated.
struct Child {
  std::string program;
  std::vector<std::string> args;
  std::vector<std::string> env;
  fs::path out, err;
};

/// Runs a child to its end. Returns its exit status (128 + signal when killed), or -1 when it
/// could not be started (`why` says why).
int run_child(const Child& c, std::string* why = nullptr) {
  process::Command cmd{c.program, {c.program}, c.env, c.out.string(), c.err.string()};
  cmd.argv.insert(cmd.argv.end(), c.args.begin(), c.args.end());
  std::string reason;
  const pid_t pid = process::spawn(cmd, reason);
  if (pid < 0) {
    if (why) *why = reason;
    return -1;
  }
  return process::wait_exit_code(pid);
}

/// The lines of a child's log that carry its verdict: chute's "chute: error: ..." and
/// "chute: run failed: ..." lines (main's messages for exit codes 2 and 1).
std::vector<std::string> verdict_lines(const fs::path& log) {
  std::vector<std::string> out;
  std::istringstream in(read_text(log));
  for (std::string line; std::getline(in, line);)
    if (line.rfind("chute: ", 0) == 0) out.push_back(line);
  return out;
}

void heading(int step, int steps, const std::string& what) {
  std::cout << "\n== " << step << "/" << steps << " " << what << " "
            << std::string(what.size() < 70 ? 70 - what.size() : 2, '=') << "\n";
}

// ---------------------------------------------------------------- the demo's files
struct Layout {
  fs::path dir, grid, base, sweep, calibration, calibrate_log, compare_json, compare_log,
      predict_json, predict_txt, figures, notebooks;
};

Layout layout(const DemoOptions& o) {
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
void print_intro(const DemoOptions& o, const Layout& l) {
  std::cout << "chute demo: the whole pipeline on a SMALL, SHORT sweep, in minutes on one core.\n\n"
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

// ---------------------------------------------------------------- 3. calibration
struct CalibrationOutcome {
  std::string spec = "paper"; ///< for compare and predict: the file, or "paper"
  bool calibrated = false;
  std::string summary;
};

CalibrationOutcome calibrate(const Layout& l, const std::vector<std::string>& run_files,
                             std::vector<std::string>& broken) {
  CalibrationOutcome out;
  std::error_code ec;
  fs::remove(l.calibration, ec); // never leave an earlier demo's file behind
  Child c{process::self_exe(), {"calibrate", "closures"}, environment({}, {}), l.calibrate_log, {}};
  c.args.insert(c.args.end(), run_files.begin(), run_files.end());
  c.args.insert(c.args.end(), {"-o", l.calibration.string(), "--allow-partial"});
  std::cout << "  chute calibrate closures <" << run_files.size() << " run files> -o "
            << l.calibration.string() << " --allow-partial   (report: " << l.calibrate_log.string()
            << ")\n";
  std::string why;
  const int rc = run_child(c, &why);
  if (rc == 0 && fs::exists(l.calibration)) {
    out.spec = l.calibration.string();
    out.calibrated = true;
    (void)continuum::read_calibration(out.spec); // the model's reader accepts it (or throws)
    const toml::table t = toml::parse_file(out.spec);
    std::cout << "  calibrated: " << l.calibration.string() << "\n";
    for (const char* table : {"friction", "friction_basal", "friction_wall", "scaling",
                              "boundary_velocity", "slip", "wall_load"})
      std::cout << "    [" << table << "] "
                << (t.contains(table) ? "fitted" : "not usable or no data: the paper's value")
                << "\n";
    namespace pp = calibration::paper;
    const auto num = [&](const char* key) { return t["friction"][key].value_or(continuum::kNaN); };
    std::cout << "    mu(Fr) (basal + wall): mu_min = " << fmt("%.3f", num("mu_min")) << " +- "
              << fmt("%.2g", num("mu_min_stderr")) << " (paper " << pp::mu_min
              << "), Fr0 = " << fmt("%.2f", num("fr0")) << " +- " << fmt("%.2g", num("fr0_stderr"))
              << " (paper " << pp::fr0 << "), mu_sat = " << fmt("%.3f", num("mu_sat"))
              << (t["friction"]["mu_sat_fixed"].value_or(false) ? " fixed" : "") << " (paper "
              << pp::mu_sat << ")\n";
    out.summary = "calibrated (" + l.calibration.string() + ")";
    return out;
  }
  // Not usable on these runs: say why and go on with the paper's constants. The file written in
  // its place holds no table, which every reader takes as "the paper's constants" (defaults).
  if (rc < 0 || (rc != 1 && rc != 2)) {
    broken.push_back("chute calibrate closures " +
                     (rc < 0 ? "could not be started (" + why + ")"
                             : "ended with exit status " + std::to_string(rc)) +
                     " (" + l.calibrate_log.string() + ")");
  }
  std::cout << "  NOT CALIBRATED: the fits are not usable on these short runs";
  const auto lines = verdict_lines(l.calibrate_log);
  std::cout << (lines.empty() ? "." : ":") << "\n";
  for (const auto& line : lines) std::cout << "    " << line << "\n";
  std::cout << "  Going on with the paper's constants (as --calib paper): mu_min "
            << calibration::paper::mu_min << ", Fr0 " << calibration::paper::fr0 << ", mu_sat "
            << calibration::paper::mu_sat << ", ...\n";
  calibration::Closures none;
  none.notes.push_back(
      "chute demo: the closures could not be fitted to the demo's short runs (see "
      "calibrate.log); this file holds no table, so every reader uses its default, the paper's "
      "constants (as --calib paper)");
  calibration::write_calibration_file(l.calibration.string(), none,
                                      calibration::Provenance::current(run_files));
  std::cout << "  wrote " << l.calibration.string()
            << " without tables (readers then use the paper's constants)\n";
  out.summary = "not calibrated: the paper's constants";
  return out;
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
  const continuum::GridResult res = continuum::predict_grid(calib, req);
  {
    std::ofstream js(l.predict_json);
    continuum::write_grid_json(js, calib, req, res);
    std::ofstream tx(l.predict_txt);
    continuum::print_grid_table(tx, req, res);
    tx << "\n";
    continuum::print_phase_map(tx, req, res);
    if (!js || !tx) throw RunError("cannot write " + l.predict_json.string());
  }
  const bool fitted = calib.source != "paper";
  std::cout << "  the reduced model (lumped) over the demo's holdups, W = "
            << (std::isfinite(p.width) ? fmt("%g", p.width) : std::string("periodic")) << ", with "
            << (fitted ? calib.source : std::string("the paper's constants"))
            << " (table: " << l.predict_txt.string() << ", JSON: " << l.predict_json.string()
            << "):\n";
  const auto print_map = [&](const continuum::GridResult& r) {
    std::ostringstream map;
    continuum::print_phase_map(map, req, r);
    std::istringstream in(map.str());
    for (std::string line; std::getline(in, line);) std::cout << "    " << line << "\n";
  };
  print_map(res);
  if (fitted) {
    std::cout << "  and with the paper's constants:\n";
    print_map(continuum::predict_grid(continuum::paper_calibration(), req));
  }
}

CompareOutcome compare(const Layout& l, const std::string& spec,
                       const std::vector<std::string>& run_files,
                       const std::vector<std::string>& run_ids, std::vector<std::string>& broken) {
  // The suite itself, as `chute compare --json` writes it.
  Child c{process::self_exe(),
          {"compare", "--calib", spec, "--json"},
          environment({}, {}),
          l.compare_json,
          l.compare_log};
  c.args.insert(c.args.end(), run_files.begin(), run_files.end());
  std::string why;
  const int rc = run_child(c, &why);
  if (rc != 0 && rc != 1)
    broken.push_back("chute compare " +
                     (rc < 0 ? "could not be started (" + why + ")"
                             : "ended with exit status " + std::to_string(rc)) +
                     " (" + l.compare_log.string() + ")");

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

// ---------------------------------------------------------------- 5. figures
fs::path notebook_dir() {
  if (const char* e = std::getenv("CHUTE_NOTEBOOKS"); e && *e) return fs::path(e);
  return fs::path(CHUTE_SOURCE_DIR) / "notebooks";
}

/// Returns the PNGs written; `skipped` says why when the figures were not drawn.
std::vector<fs::path> figures(const Layout& l, const CalibrationOutcome& cal,
                              std::vector<std::string>& broken, std::string& skipped) {
  const std::string python = "/usr/bin/python3";
  const fs::path nbdir = notebook_dir();
  if (::access(python.c_str(), X_OK) != 0) {
    skipped = python + " not found: figures skipped (install python3 with nbconvert, "
                       "matplotlib, h5py, numpy)";
    return {};
  }
  fs::create_directories(l.notebooks);
  const fs::path check_log = l.notebooks / "python_check.log";
  Child check{python,
              {"-c", "import nbconvert, ipykernel, matplotlib, h5py, numpy"},
              environment({}, {}),
              check_log,
              {}};
  if (run_child(check) != 0) {
    const auto text = read_text(check_log);
    skipped = python + " lacks nbconvert, ipykernel, matplotlib, h5py or numpy: figures skipped (" +
              text.substr(0, text.find('\n')) + ")";
    return {};
  }
  std::error_code ec;
  if (!fs::exists(nbdir / (kNotebooks.front() + ".ipynb"), ec)) {
    skipped = "the notebooks are not at " + nbdir.string() +
              ": figures skipped (set CHUTE_NOTEBOOKS to the source tree's notebooks/)";
    return {};
  }
  fs::create_directories(l.figures);
  const fs::path index = fs::absolute(l.sweep / "index.csv");
  std::vector<std::string> add = {"CHUTE_INDEX=" + index.string(),
                                  "CHUTE_FIGURES=" + fs::absolute(l.figures).string(),
                                  "MPLBACKEND=Agg", "PYTHONDONTWRITEBYTECODE=1"};
  if (cal.calibrated) add.push_back("CHUTE_CALIBRATION=" + fs::absolute(l.calibration).string());
  const auto env = environment({"CHUTE_INDEX", "CHUTE_FIGURES", "CHUTE_CALIBRATION", "MPLBACKEND",
                                "PYTHONDONTWRITEBYTECODE"},
                               add);
  std::vector<fs::path> pngs;
  for (const auto& name : kNotebooks) {
    // An earlier demo's figures of this notebook go first: what is there at the end is new.
    for (const auto& e : fs::directory_iterator(l.figures, ec))
      if (e.path().extension() == ".png" && e.path().filename().string().rfind(name + "_", 0) == 0)
        fs::remove(e.path(), ec);
    const fs::path nb = nbdir / (name + ".ipynb"), log = l.notebooks / (name + ".log");
    Child c{python,
            {"-m", "nbconvert", "--to", "notebook", "--execute",
             "--ExecutePreprocessor.timeout=1200", "--output-dir",
             fs::absolute(l.notebooks).string(), nb.string()},
            env,
            log,
            {}};
    const auto t0 = Clock::now();
    std::string why;
    const int rc = run_child(c, &why);
    const double s = std::chrono::duration<double>(Clock::now() - t0).count();
    std::vector<fs::path> mine;
    for (const auto& e : fs::directory_iterator(l.figures, ec))
      if (e.path().extension() == ".png" && e.path().filename().string().rfind(name + "_", 0) == 0)
        mine.push_back(e.path());
    std::sort(mine.begin(), mine.end());
    if (rc != 0) {
      broken.push_back("notebook " + name + " failed (" +
                       (rc < 0 ? why : "exit status " + std::to_string(rc)) + "; " + log.string() +
                       ")");
      std::cout << "  " << name << ": FAILED after " << seconds_text(s) << " (" << log.string()
                << ")\n";
      continue;
    }
    std::cout << "  " << name << " (" << seconds_text(s) << "):";
    for (const auto& p : mine) std::cout << " " << p.filename().string();
    std::cout << "\n";
    pngs.insert(pngs.end(), mine.begin(), mine.end());
  }
  return pngs;
}

// ---------------------------------------------------------------- the demo
void run_demo(const DemoOptions& o) {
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
  const CalibrationOutcome cal = calibrate(l, files, broken);

  heading(4, steps, "prediction and fit-and-compare (chute predict, chute compare)");
  predict(l, plan, continuum::load_calibration(cal.spec));
  std::cout << "\n";
  const CompareOutcome cmp = compare(l, cal.spec, files, ids, broken);

  heading(5, steps, "figures (the paper's notebooks, nbconvert)");
  std::string skipped;
  const auto pngs = figures(l, cal, broken, skipped);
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

} // namespace

void add_demo_commands(CLI::App& app) {
  auto o = std::make_shared<DemoOptions>();
  auto* d = app.add_subcommand(
      "demo", "The whole pipeline in minutes: a small sweep of SHORT DEM runs, calibration, "
              "prediction, fit-and-compare and the paper's figures (illustrative numbers)");
  d->add_option("--out", o->out, "output directory (default chute_demo/)");
  d->add_option("--workers", o->workers, "runs at a time, one core each (default 1)");
  d->add_flag("--quick", o->quick,
              "two runs of 5 time units (a test of the pipeline, not of the physics)");
  d->callback([o] { run_demo(*o); });
}

} // namespace chute::cli
