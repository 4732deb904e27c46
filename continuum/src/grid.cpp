#include "chute/continuum/grid.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <map>
#include <sstream>

#include "chute/common/error.hpp"
#include "chute/continuum/compare.hpp"
#include "chute/continuum/lumped.hpp"
#include "chute/continuum/transverse.hpp"

namespace chute::continuum {

std::vector<double> parse_range(const std::string& key, const std::string& text) {
  double a = 0, b = 0;
  long n = 0;
  char c1 = 0, c2 = 0, extra = 0;
  std::istringstream is(text);
  if (!(is >> a >> c1 >> b >> c2 >> n) || c1 != ':' || c2 != ':' || (is >> extra))
    throw InputError(key + " = " + text + " is not a range; expected a:b:n (e.g. 4:12:9)");
  if (!(n >= 1 && n <= 100000))
    throw InputError(out_of_range_message(key + " (n)", std::to_string(n), "[1, 100000]"));
  if (!std::isfinite(a) || !std::isfinite(b))
    throw InputError(key + " = " + text + ": the ends must be finite numbers");
  std::vector<double> v(n);
  for (long i = 0; i < n; ++i) v[i] = n == 1 ? a : a + (b - a) * double(i) / double(n - 1);
  return v;
}

GridResult predict_grid(const Calibration& calib, const GridRequest& req) {
  GridResult res;
  res.limiting_angle.assign(req.holdups.size(), kNaN);
  LumpedOptions lo = req.lumped;
  lo.find_limiting_angle = false;
  for (size_t i = 0; i < req.holdups.size(); ++i) {
    bool limit_known = false;
    for (double a : req.angles_deg) {
      const Scene scene{req.holdups[i], rad(a), req.width};
      Prediction p = req.model == "transverse"
                         ? predict_transverse(calib, scene, req.transverse, lo)
                         : predict_lumped(calib, scene, lo);
      if (p.status == Status::runaway) {
        if (!limit_known) {
          res.limiting_angle[i] = limiting_angle(calib, scene, lo.froude_cap);
          limit_known = true;
        }
        p.limiting_angle = res.limiting_angle[i];
      }
      res.points.push_back(std::move(p));
    }
  }
  return res;
}

void print_grid_table(std::ostream& os, const GridRequest& req, const GridResult& res) {
  char line[256];
  std::snprintf(line, sizeof line, "%8s %8s %9s %10s %10s %8s %8s %8s %9s\n", "H", "theta_deg",
                "status", "V_L", "V_b", "mu_b", "mu_w", "lambda", "limit_deg");
  os << line;
  for (const auto& p : res.points) {
    auto f = [](double v) {
      char b[32];
      if (std::isfinite(v))
        std::snprintf(b, sizeof b, "%.4g", v);
      else
        std::snprintf(b, sizeof b, "-");
      return std::string(b);
    };
    std::snprintf(line, sizeof line, "%8.3g %8.3g %9s %10s %10s %8s %8s %8s %9s\n", p.scene.holdup,
                  deg(p.scene.theta), to_string(p.status), f(p.V_L).c_str(), f(p.V_b).c_str(),
                  f(p.mu_b).c_str(), f(p.mu_w).c_str(), f(p.lambda).c_str(),
                  f(deg(p.limiting_angle)).c_str());
    os << line;
  }
  (void)req;
}

void print_phase_map(std::ostream& os, const GridRequest& req, const GridResult& res) {
  const size_t na = req.angles_deg.size();
  os << "phase map (" << req.model << "): S steady, R runaway, A arrested; rows H, columns theta "
     << req.angles_deg.front() << " .. " << req.angles_deg.back() << " deg\n";
  for (size_t i = 0; i < req.holdups.size(); ++i) {
    char b[32];
    std::snprintf(b, sizeof b, "H %7.3g | ", req.holdups[i]);
    os << b;
    for (size_t j = 0; j < na; ++j) {
      const Status s = res.points[i * na + j].status;
      os << (s == Status::steady ? 'S' : s == Status::runaway ? 'R' : 'A');
    }
    os << " | limit " << json_number(deg(res.limiting_angle[i])) << " deg\n";
  }
}

void write_grid_json(std::ostream& os, const Calibration& calib, const GridRequest& req,
                     const GridResult& res) {
  os << "{\n  \"model\": " << json_string(req.model)
     << ",\n  \"calibration\": " << json_string(calib.source)
     << ",\n  \"width\": " << (std::isfinite(req.width) ? json_number(req.width) : "\"periodic\"")
     << ",\n  \"holdups\": [";
  for (size_t i = 0; i < req.holdups.size(); ++i)
    os << (i ? ", " : "") << json_number(req.holdups[i]);
  os << "],\n  \"angles_deg\": [";
  for (size_t i = 0; i < req.angles_deg.size(); ++i)
    os << (i ? ", " : "") << json_number(req.angles_deg[i]);
  os << "],\n  \"limiting_angle_deg\": [";
  for (size_t i = 0; i < res.limiting_angle.size(); ++i)
    os << (i ? ", " : "") << json_number(deg(res.limiting_angle[i]));
  os << "],\n  \"notes\": [";
  for (size_t i = 0; i < calib.notes.size(); ++i)
    os << (i ? ", " : "") << json_string(calib.notes[i]);
  os << "],\n  \"points\": [\n";
  for (size_t i = 0; i < res.points.size(); ++i) {
    os << "    ";
    Prediction p = res.points[i];
    p.notes.clear(); // the calibration notes are listed once above
    write_json(os, p, 4);
    os << (i + 1 < res.points.size() ? ",\n" : "\n");
  }
  os << "  ]\n}\n";
}

// ---- benchmarks --------------------------------------------------------------------------------
namespace {

struct Timer {
  std::clock_t c0 = std::clock();
  std::chrono::steady_clock::time_point w0 = std::chrono::steady_clock::now();
  double cpu() const { return double(std::clock() - c0) / CLOCKS_PER_SEC; }
  double wall() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
  }
};

template <class F>
double cpu_per_call(F&& f, double min_seconds = 0.2) {
  long n = 0;
  Timer t;
  do {
    f();
    ++n;
  } while (t.cpu() < min_seconds);
  return t.cpu() / n;
}

} // namespace

void run_benchmarks(std::ostream& os, const Calibration& calib) {
  char line[256];
  const Scene scene{6.0, rad(25.0), 68.0};
  const LumpedModel model(calib, scene);
  const BalanceScan scan = scan_balance(model, 1e8);
  const double v_ref = solve_balance_kinsol(model, 0.5 * (scan.v_lo + scan.v_hi));
  os << "# chute predict --bench (calibration " << calib.source
     << "; H 6, theta 25 deg, W 68 unless stated; CPU seconds per call)\n\n";

  os << "## Lumped: CVODE tolerance vs error of V_L (reference: KINSOL, |r| < 1e-14)\n";
  std::snprintf(line, sizeof line, "| %8s | %8s | %12s | %6s | %12s |\n", "rtol", "atol",
                "rel. error", "steps", "CPU s/call");
  os << line << "|---|---|---|---|---|\n";
  for (double rtol : {1e-4, 1e-6, 1e-8, 1e-10, 1e-12}) {
    LumpedOptions o;
    o.rtol = rtol;
    o.atol = rtol * 1e-2;
    LumpedIntegration r{};
    const double c = cpu_per_call([&] { r = integrate_lumped(model, o); }, 0.1);
    std::snprintf(line, sizeof line, "| %8.0e | %8.0e | %12.3e | %6ld | %12.3e |\n", rtol, o.atol,
                  std::abs(r.v - v_ref) / v_ref, r.steps, c);
    os << line;
  }

  os << "\n## Transverse: grid resolution vs error (reference: 1024 cells; rtol 1e-8)\n";
  std::snprintf(line, sizeof line, "| %6s | %12s | %12s | %7s | %10s |\n", "cells", "V_L rel err",
                "profile RMS", "steps", "CPU s");
  os << line << "|---|---|---|---|---|\n";
  TransverseOptions to;
  to.rtol = 1e-8;
  to.atol = 1e-10;
  to.cells = 1024;
  const Prediction ref = predict_transverse(calib, scene, to);
  for (int cells : {8, 16, 32, 64, 128, 256, 512}) {
    to.cells = cells;
    Prediction p;
    const double c = cpu_per_call([&] { p = predict_transverse(calib, scene, to); }, 0.05);
    std::snprintf(line, sizeof line, "| %6d | %12.3e | %12.3e | %7ld | %10.3e |\n", cells,
                  std::abs(p.V_L - ref.V_L) / ref.V_L,
                  profile_rms_relative(p.y, p.vx_y, ref.y, ref.vx_y), p.steps, c);
    os << line;
  }

  os << "\n## Transverse: CVODE tolerance vs error (64 cells; reference rtol 1e-10)\n";
  std::snprintf(line, sizeof line, "| %8s | %12s | %12s | %7s | %10s |\n", "rtol", "V_L rel err",
                "profile RMS", "steps", "CPU s");
  os << line << "|---|---|---|---|---|\n";
  to.cells = 64;
  to.rtol = 1e-10;
  to.atol = 1e-12;
  const Prediction ref64 = predict_transverse(calib, scene, to);
  for (double rtol : {1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8}) {
    to.rtol = rtol;
    to.atol = rtol * 1e-3;
    Prediction p;
    const double c = cpu_per_call([&] { p = predict_transverse(calib, scene, to); }, 0.05);
    std::snprintf(line, sizeof line, "| %8.0e | %12.3e | %12.3e | %7ld | %10.3e |\n", rtol,
                  std::abs(p.V_L - ref64.V_L) / ref64.V_L,
                  profile_rms_relative(p.y, p.vx_y, ref64.y, ref64.vx_y), p.steps, c);
    os << line;
  }

  os << "\n## Speed (targets: lumped <= 1 ms, 9 x 36 grid <= 1 s, transverse <= 50 ms)\n";
  os << "| case | CPU s | target |\n|---|---|---|\n";
  const double t_lumped = cpu_per_call([&] { predict_lumped(calib, scene); });
  std::snprintf(line, sizeof line, "| one lumped prediction (steady, 25 deg) | %.3e | 1e-3 |\n",
                t_lumped);
  os << line;
  const Scene fast{6.0, rad(40.0), 68.0};
  const double t_run = cpu_per_call([&] { predict_lumped(calib, fast); });
  std::snprintf(line, sizeof line,
                "| one lumped prediction (runaway, 40 deg, with limiting angle) | %.3e | 1e-3 |\n",
                t_run);
  os << line;
  GridRequest g;
  g.holdups = parse_range("holdup", "4:12:9");
  g.angles_deg = parse_range("angle", "15:50:36");
  const double t_grid = cpu_per_call([&] { predict_grid(calib, g); }, 0.5);
  std::snprintf(line, sizeof line,
                "| 9 x 36 lumped grid (H 4..12, theta 15..50 deg) | %.3e | 1 |\n", t_grid);
  os << line;
  const double t_tr = cpu_per_call([&] { predict_transverse(calib, scene); }, 0.3);
  std::snprintf(line, sizeof line,
                "| one transverse prediction (64 cells, rtol 1e-6) | %.3e | 5e-2 |\n", t_tr);
  os << line;
  TransverseOptions rest;
  rest.start_from_lumped = false;
  const double t_tr_rest = cpu_per_call([&] { predict_transverse(calib, scene, rest); }, 0.3);
  std::snprintf(line, sizeof line,
                "| one transverse prediction from rest (64 cells) | %.3e | - |\n", t_tr_rest);
  os << line;
}

} // namespace chute::continuum
