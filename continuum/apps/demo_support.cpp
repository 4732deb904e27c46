// What both forms of `chute demo` share; see demo_support.hpp.
#include "demo_support.hpp"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <sstream>
#include <thread>

#ifndef TOML_ASSERT
#define TOML_ASSERT(expr) static_cast<void>(0) // see dem/src/scene.cpp
#endif
#include <toml++/toml.h>

#include "chute/calibration/fits.hpp"
#include "chute/calibration/output.hpp"
#include "chute/common/error.hpp"
#include "chute/continuum/calibration.hpp"
#include "chute/process/child.hpp"

#ifndef CHUTE_SOURCE_DIR
#define CHUTE_SOURCE_DIR ""
#endif

namespace chute::cli::demo {
namespace {
using Clock = std::chrono::steady_clock;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
} // namespace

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

pid_t start_child(const Child& c, std::string& why) {
  process::Command cmd{c.program, {c.program}, c.env, c.out.string(), c.err.string()};
  cmd.argv.insert(cmd.argv.end(), c.args.begin(), c.args.end());
  return process::spawn(cmd, why);
}

int run_child(const Child& c, std::string* why, const std::function<void()>& tick) {
  std::string reason;
  const pid_t pid = start_child(c, reason);
  if (pid < 0) {
    if (why) *why = reason;
    return -1;
  }
  if (!tick) return process::wait_exit_code(pid);
  for (;;) {
    if (const auto rc = process::poll_exit_code(pid)) return *rc;
    tick();
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
  }
}

std::string child_failure(const std::string& what, int rc, const std::string& why,
                          const fs::path& log) {
  return what +
         (rc < 0 ? " could not be started (" + why + ")"
                 : " ended with exit status " + std::to_string(rc)) +
         " (" + log.string() + ")";
}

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

// ---------------------------------------------------------------- calibration
CalibrationOutcome calibrate(const fs::path& file, const fs::path& log,
                             const std::vector<std::string>& run_files,
                             std::vector<std::string>& broken) {
  CalibrationOutcome out;
  std::error_code ec;
  fs::remove(file, ec); // never leave an earlier demo's file behind
  Child c{process::self_exe(), {"calibrate", "closures"}, environment({}, {}), log, {}};
  c.args.insert(c.args.end(), run_files.begin(), run_files.end());
  c.args.insert(c.args.end(), {"-o", file.string(), "--allow-partial"});
  std::cout << "  chute calibrate closures <" << run_files.size() << " run files> -o "
            << file.string() << " --allow-partial   (report: " << log.string() << ")\n";
  std::string why;
  const int rc = run_child(c, &why);
  if (rc == 0 && fs::exists(file)) {
    out.spec = file.string();
    out.calibrated = true;
    (void)continuum::read_calibration(out.spec); // the model's reader accepts it (or throws)
    const toml::table t = toml::parse_file(out.spec);
    std::cout << "  calibrated: " << file.string() << "\n";
    for (const char* table : {"friction", "friction_basal", "friction_wall", "scaling",
                              "boundary_velocity", "slip", "wall_load"})
      std::cout << "    [" << table << "] "
                << (t.contains(table) ? "fitted" : "not usable or no data: the paper's value")
                << "\n";
    namespace pp = calibration::paper;
    const auto num = [&](const char* key) { return t["friction"][key].value_or(kNaN); };
    std::cout << "    mu(Fr) (basal + wall): mu_min = " << fmt("%.3f", num("mu_min")) << " +- "
              << fmt("%.2g", num("mu_min_stderr")) << " (paper " << pp::mu_min
              << "), Fr0 = " << fmt("%.2f", num("fr0")) << " +- " << fmt("%.2g", num("fr0_stderr"))
              << " (paper " << pp::fr0 << "), mu_sat = " << fmt("%.3f", num("mu_sat"))
              << (t["friction"]["mu_sat_fixed"].value_or(false) ? " fixed" : "") << " (paper "
              << pp::mu_sat << ")\n";
    out.summary = "calibrated (" + file.string() + ")";
    return out;
  }
  // Not usable on these runs: say why and go on with the paper's constants. The file written in
  // its place holds no table, which every reader takes as "the paper's constants" (defaults).
  if (rc < 0 || (rc != 1 && rc != 2))
    broken.push_back(child_failure("chute calibrate closures", rc, why, log));
  std::cout << "  NOT CALIBRATED: the fits are not usable on these runs";
  const auto lines = verdict_lines(log);
  std::cout << (lines.empty() ? "." : ":") << "\n";
  for (const auto& line : lines) std::cout << "    " << line << "\n";
  std::cout << "  Going on with the paper's constants (as --calib paper): mu_min "
            << calibration::paper::mu_min << ", Fr0 " << calibration::paper::fr0 << ", mu_sat "
            << calibration::paper::mu_sat << ", ...\n";
  calibration::Closures none;
  none.notes.push_back(
      "chute demo: the closures could not be fitted to the demo's runs (see "
      "calibrate.log); this file holds no table, so every reader uses its default, the paper's "
      "constants (as --calib paper)");
  calibration::write_calibration_file(file.string(), none,
                                      calibration::Provenance::current(run_files));
  std::cout << "  wrote " << file.string()
            << " without tables (readers then use the paper's constants)\n";
  out.summary = "not calibrated: the paper's constants";
  return out;
}

void compare_child(const std::string& spec, const std::vector<std::string>& run_files,
                   const fs::path& json, const fs::path& log, std::vector<std::string>& broken) {
  Child c{
      process::self_exe(), {"compare", "--calib", spec, "--json"}, environment({}, {}), json, log};
  c.args.insert(c.args.end(), run_files.begin(), run_files.end());
  std::string why;
  const int rc = run_child(c, &why);
  if (rc != 0 && rc != 1) broken.push_back(child_failure("chute compare", rc, why, log));
}

continuum::GridResult predict_map(const continuum::Calibration& calib,
                                  const continuum::GridRequest& req, const fs::path& json,
                                  const fs::path& txt) {
  const continuum::GridResult res = continuum::predict_grid(calib, req);
  if (!json.empty()) {
    std::ofstream js(json);
    continuum::write_grid_json(js, calib, req, res);
    std::ofstream tx(txt);
    continuum::print_grid_table(tx, req, res);
    tx << "\n";
    continuum::print_phase_map(tx, req, res);
    if (!js || !tx) throw RunError("cannot write " + json.string() + " or " + txt.string());
  }
  std::ostringstream map;
  continuum::print_phase_map(map, req, res);
  std::istringstream in(map.str());
  for (std::string line; std::getline(in, line);) std::cout << "    " << line << "\n";
  return res;
}

// ---------------------------------------------------------------- figures
fs::path notebook_dir() {
  if (const char* e = std::getenv("CHUTE_NOTEBOOKS"); e && *e) return fs::path(e);
  return fs::path(CHUTE_SOURCE_DIR) / "notebooks";
}

std::vector<fs::path> figures(const NotebookRun& run, std::vector<std::string>& broken,
                              std::string& skipped) {
  const std::string python = "/usr/bin/python3";
  const fs::path nbdir = notebook_dir();
  if (::access(python.c_str(), X_OK) != 0) {
    skipped = python + " not found: figures skipped (install python3 with nbconvert, "
                       "matplotlib, h5py, numpy)";
    return {};
  }
  fs::create_directories(run.executed);
  const fs::path check_log = run.executed / "python_check.log";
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
  if (!fs::exists(nbdir / (run.names.front() + ".ipynb"), ec)) {
    skipped = "the notebooks are not at " + nbdir.string() +
              ": figures skipped (set CHUTE_NOTEBOOKS to the source tree's notebooks/)";
    return {};
  }
  fs::create_directories(run.figures);
  const auto mine = [&](const std::string& name) {
    std::vector<fs::path> out;
    for (const auto& e : fs::directory_iterator(run.figures, ec))
      if (e.path().extension() == ".png" && e.path().filename().string().rfind(name + "_", 0) == 0)
        out.push_back(e.path());
    std::sort(out.begin(), out.end());
    return out;
  };
  // An earlier demo's figures and executed notebooks go first: what is there at the end is new.
  for (const auto& name : run.names) {
    for (const auto& p : mine(name)) fs::remove(p, ec);
    fs::remove(run.executed / (name + ".ipynb"), ec);
  }
  std::vector<std::string> drop{"MPLBACKEND", "PYTHONDONTWRITEBYTECODE"};
  for (const auto& v : run.env) drop.push_back(v.substr(0, v.find('=')));
  std::vector<std::string> add = run.env;
  add.insert(add.end(), {"MPLBACKEND=Agg", "PYTHONDONTWRITEBYTECODE=1"});
  const fs::path log = run.executed / "nbconvert.log";
  Child c{python,
          {"-m", "nbconvert", "--to", "notebook", "--execute", "--ExecutePreprocessor.timeout=1200",
           "--output-dir", fs::absolute(run.executed).string()},
          environment(drop, add),
          log,
          {}};
  for (const auto& name : run.names) c.args.push_back((nbdir / (name + ".ipynb")).string());
  const auto t0 = Clock::now();
  std::string why;
  const int rc = run_child(c, &why, run.tick);
  const double s = std::chrono::duration<double>(Clock::now() - t0).count();
  // nbconvert executes them in order and stops at the first that fails: that one has no
  // executed copy, nor has any after it.
  std::vector<fs::path> pngs;
  std::vector<std::string> not_run;
  bool failed_seen = false;
  for (const auto& name : run.names) {
    if (failed_seen) {
      not_run.push_back(name);
      continue;
    }
    if (rc != 0 && !fs::exists(run.executed / (name + ".ipynb"), ec)) {
      failed_seen = true;
      std::string what = "notebook " + name + " failed (" +
                         (rc < 0 ? why : "exit status " + std::to_string(rc)) + "; " +
                         log.string() + ")";
      broken.push_back(what);
      std::cout << "  " << name << ": FAILED (" << log.string() << ")\n";
      continue;
    }
    const auto p = mine(name);
    std::cout << "  " << name << ":";
    for (const auto& f : p) std::cout << " " << f.filename().string();
    std::cout << "\n";
    pngs.insert(pngs.end(), p.begin(), p.end());
  }
  if (rc != 0 && !failed_seen)
    broken.push_back("nbconvert " +
                     (rc < 0 ? "could not be started (" + why + ")"
                             : "ended with exit status " + std::to_string(rc)) +
                     " (" + log.string() + ")");
  if (!not_run.empty()) {
    std::string list;
    for (const auto& n : not_run) list += (list.empty() ? "" : ", ") + n;
    std::cout << "  not run (after the failure): " << list << "\n";
  }
  std::cout << "  " << run.names.size() << " notebooks in " << seconds_text(s)
            << " (executed: " << run.executed.string() << "/)\n";
  return pngs;
}

} // namespace chute::cli::demo
