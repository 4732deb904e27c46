// `chute demo`: the README's first command. On the committed dataset (data/dem/: steady DEM runs
// at the paper's geometry) it calibrates the closures (`chute calibrate closures`), predicts the
// (H, theta) map with the reduced model, runs the fit-and-compare suite in sample (`chute
// compare`) and out of sample (`chute validate`), prints the model against the DEM, and draws the
// paper's figures from the dataset (the notebooks, nbconvert). Alongside, one short DEM run of a
// campaign scene (scenes/campaign/H6.toml at 27 deg) shows the engine at work: a demonstration,
// not a result, and in no number of the table. `--sweep` and `--quick` run the older pipeline
// check on a tiny sweep instead (demo_sweep.cpp).
//
// Orchestration only: every number comes from the sweep, calibration and continuum libraries or
// from the same executable run as a child process (calibrate, compare, validate, dem run), so
// the demo computes nothing that those commands do not. Exit codes: 0 when the pipeline ran
// (whatever the fits and the tolerances say: the demo reports them), 1 when a step broke (a
// child crashed, a notebook failed), 2 bad usage or no dataset.
//
// It drives every part, so it sits with the pipeline's last stage; like every apps/ file it is
// compiled into the executable only, never into a part's library.
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <map>
#include <memory>
#include <optional>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "chute/cli/registry.hpp"
#include "chute/common/error.hpp"
#include "chute/continuum/calibration.hpp"
#include "chute/continuum/compare.hpp"
#include "chute/continuum/grid.hpp"
#include "chute/continuum/transverse.hpp"
#include "chute/process/child.hpp"
#include "chute/runfile/summary.hpp"
#include "chute/sweep/grid.hpp"
#include "chute/sweep/sweep.hpp"
#include "demo_scene_text.hpp" // generated from scenes/ (top-level CMakeLists.txt)
#include "demo_support.hpp"

#ifndef CHUTE_SOURCE_DIR
#define CHUTE_SOURCE_DIR ""
#endif

namespace chute::cli {
namespace {
namespace fs = std::filesystem;
namespace cm = chute::continuum;
using namespace demo;
using Clock = std::chrono::steady_clock;

struct DemoOptions {
  std::string out, data = "data/dem";
  double dem_duration = 20.0;
  int workers = 1;
  bool sweep = false, quick = false;
};

// The short run: this angle of the campaign's H = 6 grid (embedded scenes/campaign/H6.toml), a
// supported flow whose committed run (data/dem/campaign/H6_theta27.h5) started from the same
// packing.
constexpr double kShortRunAngle = 27.0;
constexpr const char* kShortRunGridPath = "scenes/campaign/H6.toml";

// The figures: the paper's six notebooks on the dataset's index, and the model against the DEM.
const std::vector<std::string> kPaperNotebooks = {"paper_friction",      "paper_scaling",
                                                  "paper_profiles",      "paper_cross_sections",
                                                  "paper_phase_diagram", "paper_order_parameters"};
constexpr const char* kModelNotebook = "model_vs_dem";

std::string pct(double model, double dem) {
  if (!std::isfinite(model) || !std::isfinite(dem) || dem == 0) return "-";
  return fmt("%+.1f%%", 100.0 * (model - dem) / dem);
}

std::string holdup_label(const std::vector<double>& hs) { // as `chute validate` names its files
  std::ostringstream os;
  for (size_t i = 0; i < hs.size(); ++i) os << (i ? "+" : "") << "H" << hs[i];
  return os.str();
}

// ---------------------------------------------------------------- the dataset
struct DatasetRun {
  runfile::RunSummary s;
  std::string id; ///< file stem, or the path below the dataset when stems repeat
};
struct Dataset {
  fs::path dir;
  std::vector<DatasetRun> runs; ///< the steady runs, by holdup, then angle
  std::vector<std::string> left_out;
  std::vector<double> holdups;
  std::vector<std::string> files() const {
    std::vector<std::string> f;
    for (const auto& r : runs) f.push_back(r.s.path);
    return f;
  }
};

std::vector<fs::path> h5_files(const fs::path& dir) {
  std::vector<fs::path> out;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec))
    if (e.is_regular_file() && e.path().extension() == ".h5" &&
        e.path().filename().string().rfind("index", 0) != 0) // index.h5 is the index, not a run
      out.push_back(e.path());
  std::sort(out.begin(), out.end());
  return out;
}

/// Every steady run of DIR/campaign/ and DIR/, one per point (H, theta, W): the campaign's map
/// runs (H<h>_theta<a>.h5; its checks, seeds and `_repeatN` reruns are left out) before the
/// first dataset's (its H = 6, 20 deg pilot), and in a folder the first by name.
Dataset find_dataset(const fs::path& dir) {
  Dataset d;
  d.dir = dir;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) {
    std::string msg = "no DEM dataset at '" + dir.string() + "' (" + fs::absolute(dir).string() +
                      "): `chute demo` reads the committed runs (data/dem/ in the repository); "
                      "run it from the repository's root or give --data DIR";
    const fs::path src = fs::path(CHUTE_SOURCE_DIR) / "data" / "dem";
    if (!std::string(CHUTE_SOURCE_DIR).empty() && fs::is_directory(src, ec))
      msg += " (this build's: --data " + src.string() + ")";
    throw InputError(msg + "; `chute demo --sweep` needs no dataset");
  }
  const auto same_point = [](const runfile::RunSummary& a, const runfile::RunSummary& b) {
    return std::abs(a.holdup - b.holdup) < 1e-9 && std::abs(a.angle_deg - b.angle_deg) < 1e-9 &&
           (a.width == b.width || (std::isnan(a.width) && std::isnan(b.width)));
  };
  std::vector<runfile::RunSummary> all;
  std::vector<fs::path> paths;
  // The campaign's map points are H<h>_theta<a>.h5; its checks (cost, softening,
  // continuation), other seeds and reruns are not points of the map at its setting.
  static const std::regex map_point(R"(H[0-9.]+_theta[0-9.]+)");
  for (const auto& p : h5_files(dir / "campaign")) {
    if (std::regex_match(p.stem().string(), map_point))
      paths.push_back(p);
    else
      d.left_out.push_back(fs::relative(p, dir).string() +
                           " (a check, another seed or a rerun: not a point of the map)");
  }
  for (const auto& p : h5_files(dir)) paths.push_back(p);
  for (const auto& p : paths) {
    runfile::RunSummary s = runfile::read_run_summary(p);
    if (s.steady) { // a point is taken by its first steady run
      const auto twin = std::find_if(all.begin(), all.end(),
                                     [&](const auto& c) { return c.steady && same_point(c, s); });
      if (twin != all.end()) {
        d.left_out.push_back(fs::relative(p, dir).string() + " (at the point of " +
                             fs::relative(twin->path, dir).string() + ": one run a point)");
        continue;
      }
    }
    all.push_back(std::move(s));
  }
  std::map<std::string, int> stems;
  for (const auto& s : all) ++stems[fs::path(s.path).stem().string()];
  for (auto& s : all) {
    if (!s.steady) {
      d.left_out.push_back(fs::relative(s.path, dir).string() + " (not steady: " + s.state + ")");
      continue;
    }
    const std::string stem = fs::path(s.path).stem().string();
    const std::string id =
        stems[stem] > 1 ? fs::relative(s.path, dir).replace_extension().string() : stem;
    if (std::find(d.holdups.begin(), d.holdups.end(), s.holdup) == d.holdups.end())
      d.holdups.push_back(s.holdup);
    d.runs.push_back({std::move(s), id});
  }
  std::sort(d.runs.begin(), d.runs.end(), [](const DatasetRun& a, const DatasetRun& b) {
    return a.s.holdup != b.s.holdup ? a.s.holdup < b.s.holdup : a.s.angle_deg < b.s.angle_deg;
  });
  std::sort(d.holdups.begin(), d.holdups.end());
  if (d.runs.empty())
    throw InputError("no steady run file (*.h5) in '" + dir.string() + "' or '" +
                     (dir / "campaign").string() + "': nothing to calibrate on");
  return d;
}

const DatasetRun* find_run(const Dataset& d, double holdup, double angle_deg) {
  for (const auto& r : d.runs)
    if (std::abs(r.s.holdup - holdup) < 1e-9 && std::abs(r.s.angle_deg - angle_deg) < 1e-9)
      return &r;
  return nullptr;
}

std::string list_of(const std::vector<double>& v) {
  std::string s;
  for (double x : v) s += (s.empty() ? "" : ", ") + fmt("%g", x);
  return s;
}

// ---------------------------------------------------------------- the short DEM run
/// One `chute dem run` child of a campaign scene, cut to a few time units, started first and
/// watched while the analysis runs. Its progress line comes from its log (one line a second).
class ShortRun {
public:
  ShortRun(const fs::path& dir, double duration) : dir_(dir), duration_(duration) {}
  ~ShortRun() { // the demo stopped early (an error): the run checkpoints and stops on SIGTERM
    if (pid_ > 0 && !rc_) {
      ::kill(pid_, SIGTERM);
      process::wait_exit_code(pid_);
    }
  }
  ShortRun(const ShortRun&) = delete;
  ShortRun& operator=(const ShortRun&) = delete;

  fs::path file() const { return dir_ / "H6_theta27_short.h5"; }
  fs::path log() const { return dir_ / "run.log"; }

  /// `steady_since`: when the committed run of this scene became steady (0: none in the data).
  void start(double steady_since, std::vector<std::string>& broken) {
    fs::create_directories(dir_);
    const sweep::Grid grid = sweep::parse_grid(kShortRunGridText, kShortRunGridPath);
    const auto runs = sweep::expand(grid);
    const auto it = std::find_if(runs.begin(), runs.end(), [](const sweep::ExpandedRun& r) {
      return std::abs(r.scene.angle_deg() - kShortRunAngle) < 1e-9;
    });
    if (it == runs.end()) throw RunError(std::string(kShortRunGridPath) + " has no 27 deg run");
    scene_ = dir_ / "H6_theta27.toml";
    write_text(scene_, it->scene_file_text);
    const std::vector<std::string> args = {"dem",
                                           "run",
                                           scene_.string(),
                                           "--set",
                                           "run.mode=\"duration\"",
                                           "--set",
                                           "run.duration=" + fmt("%g", duration_),
                                           "--threads",
                                           "1",
                                           "--progress-interval",
                                           "1",
                                           "--overwrite",
                                           "-o",
                                           file().string()};
    std::cout << "  chute";
    for (const auto& a : args) std::cout << " " << a;
    std::cout << "\n  (log: " << log().string() << ")\n"
              << "  A DEMONSTRATION, NOT A RESULT: the campaign's scene at H = 6, theta = 27 deg ("
              << it->scene.grain_count() << " grains, L = " << fmt("%g", it->scene.length)
              << ", W = " << fmt("%g", it->scene.width) << ")\n  from rest for "
              << fmt("%g", duration_) << " time units on one thread, alongside the analysis; "
              << (steady_since > 0
                      ? "its committed run became steady at t = " + fmt("%.0f", steady_since) + "."
                      : std::string("real runs need ~10^3 to become steady."))
              << "\n  It is in no number below; its V_L(t) is shown at the end.\n";
    std::string why;
    t0_ = Clock::now();
    pid_ = start_child({process::self_exe(), args, environment({}, {}), log(), {}}, why);
    if (pid_ < 0) broken.push_back("the short DEM run could not be started (" + why + ")");
  }

  bool started() const { return pid_ > 0; }

  /// The run's last progress line ("t = ... / ..."), or a word while it starts up.
  std::string progress() const {
    std::istringstream in(read_text(log()));
    std::string last = "starting (building the packing of grains)";
    for (std::string line; std::getline(in, line);)
      if (line.rfind("t = ", 0) == 0) last = line;
    return last;
  }

  /// A progress line, at most every `every` seconds (0: now). Polls the child.
  void note(double every = 0) {
    if (!started() || rc_) return;
    if (const auto rc = process::poll_exit_code(pid_)) {
      finished(*rc);
      return;
    }
    const auto now = Clock::now();
    if (every > 0 && std::chrono::duration<double>(now - last_note_).count() < every) return;
    last_note_ = now;
    const std::string line = progress();
    noted_ = noted_ || line.rfind("t = ", 0) == 0;
    std::cout << "  [short DEM run] " << line << "\n" << std::flush;
  }

  /// Waits for the run's end; on a terminal the progress line is rewritten in place.
  void wait() {
    if (!started()) return;
    const bool tty = ::isatty(STDOUT_FILENO) == 1;
    while (!rc_) {
      if (const auto rc = process::poll_exit_code(pid_)) {
        finished(*rc);
        break;
      }
      if (tty) {
        const std::string line = progress();
        std::printf("\r  [short DEM run] %-100s", line.c_str());
        noted_ = noted_ || line.rfind("t = ", 0) == 0;
      } else
        note(10);
      std::fflush(stdout);
      std::this_thread::sleep_for(std::chrono::milliseconds(500));
    }
    if (tty) std::printf("\r  [short DEM run] %-100s\n", progress().c_str());
  }

  /// Exit status (after wait), and the wall time of the child.
  int exit_code() const { return rc_.value_or(-1); }
  double wall_s() const { return wall_s_; }
  const fs::path& scene() const { return scene_; }

private:
  void finished(int rc) {
    rc_ = rc;
    wall_s_ = std::chrono::duration<double>(Clock::now() - t0_).count();
    // A run that ended before a note showed its progress still shows where it got.
    if (!noted_) std::cout << "  [short DEM run] " << progress() << "\n" << std::flush;
    noted_ = true;
  }
  fs::path dir_, scene_;
  double duration_, wall_s_ = 0;
  pid_t pid_ = -1;
  std::optional<int> rc_;
  Clock::time_point t0_{}, last_note_{};
  bool noted_ = false; // a progress line ("t = ...") has been shown
};

/// V_L(t) of the short run next to the committed run's at the same times.
void report_short_run(const ShortRun& run, const DatasetRun* committed,
                      std::vector<std::string>& broken) {
  if (!run.started()) return;
  if (run.exit_code() != 0) {
    broken.push_back(
        child_failure("the short DEM run (chute dem run)", run.exit_code(), "", run.log()));
    std::cout << "  FAILED (exit " << run.exit_code() << "): see " << run.log().string() << "\n";
    return;
  }
  // The run's own closing lines (time reached, V_L, steady: no, the file).
  {
    std::istringstream in(read_text(run.log()));
    bool tail = false;
    for (std::string line; std::getline(in, line);) {
      tail = tail || line.rfind("chute dem run: finished", 0) == 0;
      if (tail) std::cout << "  " << line << "\n";
    }
  }
  const runfile::SpinUpSeries mine = runfile::read_spin_up_series(run.file().string());
  std::optional<runfile::SpinUpSeries> ref;
  try {
    if (committed) ref = runfile::read_spin_up_series(committed->s.path);
    if (ref && (!ref->from_rest || ref->time.empty())) ref.reset(); // a continuation: no match
  } catch (const InputError&) { // a summary-only export: nothing to set beside it
  }
  if (mine.time.empty()) {
    std::cout << "  (no V_L sample yet: the series is written every 0.5 time units)\n";
    return;
  }
  std::cout << "  V_L(t) so far [sqrt(gD)], from rest, NOT steady"
            << (ref ? "; next to the committed run of the same scene (" +
                          fs::path(committed->s.path).filename().string() + ")"
                    : std::string(""))
            << ":\n";
  std::printf("    %8s  %10s  %s\n", "t", "this run", ref ? "committed run" : "");
  const size_t n = mine.time.size(), rows = std::min<size_t>(n, 6);
  int same = 0, compared = 0;
  for (size_t k = 0; k < n; ++k) {
    if (!ref || k >= ref->v_l.size() || std::abs(ref->time[k] - mine.time[k]) > 1e-9) continue;
    ++compared;
    same += ref->v_l[k] == mine.v_l[k];
  }
  for (size_t r = 0; r < rows; ++r) {
    const size_t k = (r + 1) * n / rows - 1;
    const bool have = ref && k < ref->v_l.size();
    std::printf("    %8.2f  %10.4f  %s\n", mine.time[k], mine.v_l[k],
                have ? fmt("%.4f", ref->v_l[k]).c_str() : "");
  }
  if (ref && compared > 0)
    std::cout << "  " << same << " of " << compared << " samples "
              << (same == compared ? "are the committed run's, to the last bit (same scene, same "
                                     "seed, same packing)"
                                   : "equal the committed run's (the engine changed since it ran)")
              << ".\n";
  if (committed) {
    const auto& s = committed->s;
    std::cout << "  The committed run went on to t = " << fmt("%.0f", s.duration)
              << ", steady from t = " << fmt("%.0f", s.steady_since)
              << ": V_L = " << fmt("%.2f", s.value("V_L")) << " +- "
              << fmt("%.2g", s.stderr_of("V_L")) << " (in the table above).\n";
  }
}

// ---------------------------------------------------------------- model vs DEM
struct TableOutcome {
  int passed = 0, failed = 0;
  std::map<std::string, int> failed_by; ///< metric -> runs that fail it
};

/// The calibration that did not see holdup h: `chute validate`'s file trained on the others.
std::optional<cm::Calibration>
out_of_sample_calibration(const fs::path& dir, const std::vector<double>& holdups, double h) {
  const double first = holdups.front();
  std::vector<double> rest(holdups.begin() + 1, holdups.end());
  const std::vector<double> train = h == first ? rest : std::vector<double>{first};
  const fs::path p = dir / ("calibration_train_" + holdup_label(train) + ".toml");
  std::error_code ec;
  if (!fs::exists(p, ec)) return std::nullopt;
  return cm::read_calibration(p.string());
}

const cm::Metric* metric(const cm::RunComparison& r, const std::string& key) {
  for (const auto& m : r.metrics)
    if (m.key == key) return &m;
  return nullptr;
}

std::string median_and_worst(std::vector<std::pair<double, std::string>> errs) {
  if (errs.empty()) return "-";
  std::sort(errs.begin(), errs.end());
  const double med = errs.size() % 2
                         ? errs[errs.size() / 2].first
                         : 0.5 * (errs[errs.size() / 2 - 1].first + errs[errs.size() / 2].first);
  return "median " + fmt("%.1f %%", 100 * med) + ", largest " +
         fmt("%.1f %%", 100 * errs.back().first) + " (" + errs.back().second + ")";
}

TableOutcome model_vs_dem(const Dataset& d, const std::string& spec, const fs::path& validate_dir,
                          bool validated, const fs::path& table_file) {
  const cm::Calibration in = cm::load_calibration(spec);
  std::map<double, std::optional<cm::Calibration>> out;
  if (validated)
    for (double h : d.holdups) out[h] = out_of_sample_calibration(validate_dir, d.holdups, h);
  const cm::CompareOptions opt; // `chute compare`'s defaults, as the child above
  TableOutcome res;
  std::vector<std::pair<double, std::string>> e_in, e_out, e_vb;
  int model_steady = 0;
  // A model value and its error against the DEM, "  10.89  +6.3%", or "-".
  const auto cell = [](const cm::Metric* m) {
    if (!m || !std::isfinite(m->model)) return std::string(14, ' ') + "-";
    char c[64];
    std::snprintf(c, sizeof c, "%7.2f %6s", m->model, pct(m->model, m->dem).c_str());
    return std::string(c);
  };
  std::ostringstream t;
  char b[512];
  std::snprintf(b, sizeof b, "  %-12s %2s %5s %-6s | %7s %14s %14s | %7s %14s | %5s %5s | %s\n",
                "run", "H", "theta", "regime", "V_L DEM", "in-sample", "out of sample", "V_b DEM",
                "in-sample", "mu_b", "model", "chute compare");
  t << b;
  for (const auto& r : d.runs) {
    const cm::RunComparison c = cm::compare_run(in, r.s, opt);
    model_steady += c.model_status == "steady";
    const cm::Metric* vl = metric(c, "V_L");
    const cm::Metric* vb = metric(c, "V_b");
    const cm::Metric* mb = metric(c, "mu_b");
    std::optional<cm::RunComparison> o;
    if (const auto it = out.find(r.s.holdup); it != out.end() && it->second)
      o = cm::compare_run(*it->second, r.s, opt);
    const cm::Metric* vl_out = o ? metric(*o, "V_L") : nullptr;
    if (vl && std::isfinite(vl->rel_error)) e_in.push_back({vl->rel_error, r.id});
    if (vl_out && std::isfinite(vl_out->rel_error)) e_out.push_back({vl_out->rel_error, r.id});
    if (vb && std::isfinite(vb->rel_error)) e_vb.push_back({vb->rel_error, r.id});
    std::string verdict = c.outcome;
    if (c.outcome == "fail") {
      ++res.failed;
      std::string keys;
      for (const auto& m : c.metrics)
        if (!m.pass) {
          keys += (keys.empty() ? "" : ", ") + (m.key == "profile_vx_y" ? "v_x(y)" : m.key);
          ++res.failed_by[m.key];
        }
      verdict += ": " + (keys.empty() ? c.reason : keys);
    } else if (c.outcome == "pass") {
      ++res.passed;
    }
    std::snprintf(b, sizeof b, "  %-12s %2g %5g %-6s | %7.2f %s %s | %7.2f %s | %5.3f %5.3f | %s\n",
                  r.id.c_str(), r.s.holdup, r.s.angle_deg, r.s.regime.c_str(), r.s.value("V_L"),
                  cell(vl).c_str(), cell(vl_out).c_str(),
                  r.s.has("V_b") ? r.s.value("V_b") : cm::kNaN, cell(vb).c_str(),
                  r.s.has("mu_b") ? r.s.value("mu_b") : cm::kNaN, mb ? mb->model : cm::kNaN,
                  verdict.c_str());
    t << b;
  }
  t << "  V_L, V_b in sqrt(gD); model: the lumped model and (model - DEM)/DEM; regime: the DEM's.\n"
    << "  in-sample: calibrated on all " << d.runs.size() << " runs (" << spec << ").\n";
  if (validated)
    t << "  out of sample: calibrated on the other holdup(s) only (`chute validate`, "
      << validate_dir.string() << "/).\n";
  t << "  V_L in sample: " << median_and_worst(e_in) << "\n";
  if (!e_out.empty()) t << "  V_L out of sample: " << median_and_worst(e_out) << "\n";
  t << "  V_b in sample: " << median_and_worst(e_vb) << "\n"
    << "  phase: the DEM steady at all " << d.runs.size() << ", the model steady at "
    << model_steady << " of them\n";
  std::cout << t.str();
  write_text(table_file, t.str());
  return res;
}

// ---------------------------------------------------------------- the demo
void run_dataset_demo(const DemoOptions& o) {
  const auto t0 = Clock::now();
  if (!(o.dem_duration > 0 && o.dem_duration <= 1000))
    throw InputError(
        out_of_range_message("--dem-duration", fmt("%g", o.dem_duration), "(0, 1000] time units"));
  const fs::path dir = o.out.empty() ? fs::path("chute_demo") : fs::path(o.out);
  const Dataset d = find_dataset(o.data); // before anything runs: no dataset, exit 2
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir))
    throw InputError("--out " + dir.string() + ": cannot create the directory (" + ec.message() +
                     ")");
  const int steps = 7;
  std::vector<std::string> broken; // steps of the pipeline that broke (exit 1 at the end)

  std::cout << "chute demo: the reduced model against the committed DEM dataset at the paper's "
               "geometry, and a\nshort DEM run to watch the engine; everything into "
            << dir.string() << "/ (`chute demo --sweep`: the tiny-sweep check).\n\n"
            << "  The dataset: " << d.dir.string() << "/ (docs/dataset.md), " << d.runs.size()
            << " steady runs at L = " << fmt("%g", d.runs.front().s.length)
            << ", W = " << fmt("%g", d.runs.front().s.width) << ":\n";
  for (double h : d.holdups) {
    std::vector<double> a;
    for (const auto& r : d.runs)
      if (r.s.holdup == h) a.push_back(r.s.angle_deg);
    std::cout << "    H = " << h << ": theta = " << list_of(a) << " deg\n";
  }
  std::cout << "  each run from rest until steady (hours of CPU each), then averaged.\n";
  for (const auto& l : d.left_out) std::cout << "  left out: " << l << "\n";

  heading(1, steps, "a short DEM run (chute dem run; it runs alongside the rest)");
  ShortRun dem_run(dir / "short_run", o.dem_duration);
  const DatasetRun* committed = find_run(d, 6, kShortRunAngle);
  dem_run.start(committed ? committed->s.steady_since : 0.0, broken);

  heading(2, steps, "the dataset's index (chute sweep index)");
  const std::vector<std::string> files = d.files();
  fs::path index_dir;
  const std::size_t n_index = sweep::write_index_for(files, (dir / "dataset").string(), &index_dir);
  std::cout << "  " << n_index << " runs -> " << (index_dir / "index.csv").string()
            << ", index.h5 (what the notebooks read)\n";
  dem_run.note();

  heading(3, steps,
          "calibration on the " + std::to_string(files.size()) +
              " runs (chute calibrate closures)");
  const CalibrationOutcome cal =
      calibrate(dir / "calibration.toml", dir / "calibrate.log", files, broken);
  dem_run.note();

  heading(4, steps, "the reduced model's (H, theta) map (chute predict)");
  const cm::Calibration calib = cm::load_calibration(cal.spec);
  cm::GridRequest req;
  for (double h = 2; h <= 12 + 1e-9; h += 2) req.holdups.push_back(h);
  for (double a = 14; a <= 50 + 1e-9; a += 2) req.angles_deg.push_back(a);
  req.width = d.runs.front().s.width;
  std::cout << "  lumped model, W = " << fmt("%g", req.width) << ", with " << cal.spec
            << " (table: " << (dir / "predict_grid.txt").string() << "):\n";
  predict_map(calib, req, dir / "predict_grid.json", dir / "predict_grid.txt");
  dem_run.note();

  heading(5, steps,
          "model vs DEM (chute compare; chute validate --train-holdups " +
              fmt("%g", d.holdups.front()) + ")");
  compare_child(cal.spec, files, dir / "compare.json", dir / "compare.log", broken);
  const fs::path vdir = dir / "validate";
  bool validated = false;
  if (d.holdups.size() < 2) {
    std::cout << "  (one holdup only: no out-of-sample split)\n";
  } else {
    Child v{process::self_exe(),
            {"validate", "--train-holdups", fmt("%g", d.holdups.front()), "-o", vdir.string()},
            environment({}, {}),
            dir / "validate.log",
            {}};
    v.args.insert(v.args.end(), files.begin(), files.end());
    std::string why;
    const int rc = run_child(v, &why);
    validated = rc == 0 || rc == 1; // 1: held-out runs miss their targets, a result
    if (!validated)
      broken.push_back(child_failure("chute validate", rc, why, dir / "validate.log"));
  }
  const TableOutcome table = model_vs_dem(d, cal.spec, vdir, validated, dir / "model_vs_dem.txt");
  std::cout << "  chute compare (tolerance 25 % on V_L, V_b, mu_b and the transverse model's "
               "v_x(y)): "
            << table.passed << " passed, " << table.failed << " failed";
  for (const auto& [key, n] : table.failed_by)
    std::cout << "; " << (key == "profile_vx_y" ? "v_x(y)" : key) << " misses at " << n;
  std::cout << "\n  (" << (dir / "compare.json").string() << "; the profile: docs/validation.md)\n";
  dem_run.note();

  heading(6, steps, "the paper's figures from the dataset (notebooks, nbconvert)");
  // Transverse profiles for model_vs_dem: at each holdup, the run nearest 25 deg.
  const fs::path model_dir = dir / "model";
  fs::create_directories(model_dir);
  std::string profiles, run_files;
  for (double h : d.holdups) {
    const DatasetRun* best = nullptr;
    for (const auto& r : d.runs)
      if (r.s.holdup == h &&
          (!best || std::abs(r.s.angle_deg - 25) < std::abs(best->s.angle_deg - 25)))
        best = &r;
    const cm::Prediction p =
        cm::predict_transverse(calib, {h, cm::rad(best->s.angle_deg), best->s.width}, {}, {});
    const fs::path f = model_dir / ("profile_" + best->id + ".json");
    std::ostringstream js;
    cm::write_json(js, p);
    write_text(f, js.str() + "\n");
    profiles += (profiles.empty() ? "" : ",") + fs::absolute(f).string();
  }
  for (const auto& f : files)
    run_files += (run_files.empty() ? "" : ",") + fs::absolute(f).string();
  NotebookRun nr;
  nr.names = kPaperNotebooks;
  nr.names.push_back(kModelNotebook);
  nr.figures = dir / "figures";
  nr.executed = dir / "notebooks";
  const std::string figs = fs::absolute(nr.figures).string();
  nr.env = {"CHUTE_INDEX=" + fs::absolute(index_dir / "index.csv").string(),
            "CHUTE_FIGURES=" + figs,
            "MODEL_GRID=" + fs::absolute(dir / "predict_grid.json").string(),
            "MODEL_PROFILES=" + profiles,
            "RUN_FILES=" + run_files,
            "OUT_DIR=" + figs,
            "FIG_PREFIX=" + std::string(kModelNotebook) + "_"};
  if (cal.calibrated) nr.env.push_back("CHUTE_CALIBRATION=" + fs::absolute(cal.spec).string());
  nr.tick = [&dem_run] { dem_run.note(20); };
  std::string skipped;
  const auto pngs = figures(nr, broken, skipped);
  if (!skipped.empty()) std::cout << "  " << skipped << "\n";

  heading(7, steps, "the short DEM run");
  dem_run.wait();
  report_short_run(dem_run, committed, broken);

  const double wall = std::chrono::duration<double>(Clock::now() - t0).count();
  const auto row = [](const std::string& files, const std::string& what) {
    std::printf("    %-44s %s\n", files.c_str(), what.c_str());
  };
  std::cout << "\n== summary " << std::string(66, '=') << "\n  " << dir.string() << "/\n";
  row("dataset/index.csv, index.h5",
      std::to_string(d.runs.size()) + " steady DEM runs of " + d.dir.string() + "/");
  row("calibration.toml, calibrate.log", cal.summary + ", on all of them");
  row("predict_grid.txt, predict_grid.json", "the reduced model's (H, theta) map");
  row("model_vs_dem.txt", "the table above");
  row("compare.json, compare.log", std::to_string(table.passed) + " passed, " +
                                       std::to_string(table.failed) + " failed (in sample)");
  if (validated) row("validate/validate.md, validate.json", "out of sample, both ways");
  row("short_run/", "the short DEM run (" + fmt("%g", o.dem_duration) +
                        " time units, not steady): scene, run file, log");
  if (!pngs.empty()) {
    row("figures/*.png, notebooks/",
        std::to_string(pngs.size()) + " figures (PNG) and the executed notebooks, e.g.");
    for (const char* f :
         {"paper_friction_mu_Fr.png", "model_vs_dem_VL_scaled.png", "paper_phase_diagram_map.png"})
      if (fs::exists(nr.figures / f, ec)) row("", (nr.figures / f).string());
  } else {
    row("(no figures)", skipped.empty() ? "see above" : skipped);
  }
  std::cout << "  wall time " << seconds_text(wall) << " (the short DEM run "
            << seconds_text(dem_run.wall_s()) << " of it, alongside)\n\n"
            << "  More: docs/validation.md (the model out of sample), docs/dataset.md (the runs), "
               "docs/sweeps.md\n  (making more runs).\n"
            << std::flush;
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
      "demo", "The whole pipeline in minutes: calibration, prediction, fit-and-compare and the "
              "paper's figures on the committed DEM dataset, with a short DEM run alongside");
  d->add_option("--out", o->out,
                "output directory (default chute_demo/, chute_demo_sweep/ with "
                "--sweep or --quick)");
  d->add_option("--data", o->data,
                "the DEM dataset (default data/dem: run it from the repository's root)");
  d->add_option("--dem-duration", o->dem_duration, "time units of the short DEM run (default 20)");
  d->add_flag("--sweep", o->sweep,
              "instead: the pipeline on a tiny sweep of 8 short DEM runs (L = W = 10)");
  d->add_flag("--quick", o->quick,
              "the tiny sweep cut to two runs of 5 time units (a test of the pipeline)");
  d->add_option("--workers", o->workers,
                "--sweep/--quick: runs at a time, one core each "
                "(default 1)");
  d->callback([o, d] {
    if (o->sweep || o->quick) {
      for (const char* opt : {"--data", "--dem-duration"})
        if (d->count(opt) > 0)
          throw InputError(std::string(opt) + " is for the dataset demo, not --sweep/--quick");
      SweepDemoOptions so; // it checks --workers and --out itself
      if (d->count("--out") > 0) so.out = o->out;
      so.workers = o->workers;
      so.quick = o->quick;
      run_sweep_demo(so);
      return;
    }
    if (d->count("--workers") > 0)
      throw InputError("--workers is for --sweep/--quick (the dataset demo runs one DEM run)");
    if (d->count("--out") > 0 && o->out.empty())
      throw InputError("--out is empty; give a directory");
    run_dataset_demo(*o);
  });
}

} // namespace chute::cli
