#pragma once
// Synthetic data of known truth for the calibration tests: points drawn from the laws of
// chute/laws/closures.hpp with Gaussian noise of known sigma (GSL's MT19937, seeded, so every
// run of the tests sees the same numbers on every platform).
#include <gsl/gsl_randist.h>
#include <gsl/gsl_rng.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <numbers>
#include <string>
#include <unistd.h>
#include <vector>

#include "chute/calibration/data.hpp"
#include "chute/calibration/gsl_raii.hpp"
#include "chute/laws/closures.hpp"
#include "chute/laws/paper.hpp"
#include "chute/runfile/summary.hpp"

namespace chute::calibration::testing {

inline RngPtr make_rng(unsigned long seed) {
  RngPtr r(gsl_rng_alloc(gsl_rng_mt19937));
  gsl_rng_set(r.get(), seed);
  return r;
}

/// The paper's friction law as truth.
inline laws::WallFriction paper_law() {
  laws::WallFriction w;
  w.mu_min = laws::paper::mu_min;
  w.mu_sat = laws::paper::mu_sat;
  w.fr0 = laws::paper::fr0;
  return w;
}

/// n points with Fr log-spaced in [fr_lo, fr_hi], mu = law(Fr) + N(0, sigma).
inline std::vector<FrictionPoint> friction_points(const laws::WallFriction& law, std::size_t n,
                                                  double fr_lo, double fr_hi, double sigma,
                                                  gsl_rng* rng,
                                                  Boundary b = Boundary::unspecified) {
  std::vector<FrictionPoint> pts;
  for (std::size_t i = 0; i < n; ++i) {
    const double t = n > 1 ? double(i) / double(n - 1) : 0.0;
    const double fr = fr_lo * std::pow(fr_hi / fr_lo, t);
    pts.push_back(
        {fr, law(fr) + gsl_ran_gaussian(rng, sigma), sigma, b, "synthetic:" + std::to_string(i)});
  }
  return pts;
}

struct Truth {
  laws::WallFriction friction = paper_law();
  laws::ScalingLaw scaling{}; // the paper's
  double vb_slope = 0.9, vb_intercept = 0.5, vw_slope = 0.8, vw_intercept = 0.3;
  double slip_slope = laws::paper::slip_slope, slip_intercept = laws::paper::slip_intercept;
  double c0 = 1.0, c1 = 0.1, p = 1.0, phi = 0.6;
  double width = 20.0;
  double mu_sigma = 0.01;
  double v_rel_sigma = 0.02; // relative standard error of the velocities
  double lambda_rel_sigma = 0.02;
  double z_rel_sigma = 0.005;
  double wall_friction = laws::paper::mu_sat;
};

/// Run summaries on a grid of holdups and angles, every closure drawn from `truth` with noise
/// of the stated standard errors. Each relation's abscissa is what the run stores (so the noise
/// sits in the fitted ordinate only, as the fits assume).
inline std::vector<runfile::RunSummary>
synthetic_runs(const Truth& t, unsigned long seed, std::vector<double> holdups = {4, 6, 8, 10, 12},
               std::vector<double> angles = {20, 25, 30, 35, 40, 45, 50}) {
  auto rng = make_rng(seed);
  std::vector<runfile::RunSummary> runs;
  int k = 0;
  for (double h : holdups)
    for (double a : angles) {
      runfile::RunSummary s;
      s.path = "synthetic_run_" + std::to_string(k++);
      s.state = "steady";
      s.steady = true;
      s.regime = "SR";
      s.steady_since = 100;
      s.duration = 500;
      s.holdup = h;
      s.angle_deg = a;
      s.length = 20;
      s.width = t.width;
      s.grain_friction = 0.33;
      s.wall_friction = t.wall_friction;
      s.stiffness = 2e5;
      const double th = a * std::numbers::pi / 180.0;
      auto put = [&](const std::string& key, double v, double e) { s.scalars[key] = {v, e}; };
      const double vl0 = t.scaling.velocity(h, th);
      const double evl = t.v_rel_sigma * std::abs(vl0) + 0.05;
      const double vl = vl0 + gsl_ran_gaussian(rng.get(), evl);
      put("V_L", vl, evl);
      const double x = vl / std::pow(h, t.scaling.alpha);
      const double vb0 = t.vb_slope * x + t.vb_intercept, vw0 = t.vw_slope * x + t.vw_intercept;
      const double evb = t.v_rel_sigma * std::abs(vb0) + 0.05,
                   evw = t.v_rel_sigma * std::abs(vw0) + 0.05;
      const double vb = vb0 + gsl_ran_gaussian(rng.get(), evb),
                   vw = vw0 + gsl_ran_gaussian(rng.get(), evw);
      put("V_b", vb, evb);
      put("V_w", vw, evw);
      const double sc = std::sqrt(h * std::cos(th));
      const double frb = vb / sc, frw = vw / sc;
      put("Fr_b", frb, evb / sc);
      put("Fr_w", frw, evw / sc);
      put("mu_b", t.friction(frb) + gsl_ran_gaussian(rng.get(), t.mu_sigma), t.mu_sigma);
      put("mu_w", t.friction(frw) + gsl_ran_gaussian(rng.get(), t.mu_sigma), t.mu_sigma);
      // slip: Fr_b = slope x + intercept + e, e ~ N(0, stderr(Fr_b)), so x = (Fr_b - intercept -
      // e)/slope
      const double e = gsl_ran_gaussian(rng.get(), evb / sc);
      const double xs = (frb - t.slip_intercept - e) / t.slip_slope;
      const double tb = 0.5 + 0.01 * h;
      put("T_b", tb, 0.01);
      put("g_b", xs * std::sqrt(tb), 0.01);
      // wall load: lambda = H/(phi W) (c0 + c1 Fr^p), Fr = V_L / sqrt(H cos theta)
      laws::WallLoad wl;
      wl.phi = t.phi;
      wl.c0 = t.c0;
      wl.c1 = t.c1;
      wl.p = t.p;
      const double lam0 = wl(h, t.width, laws::froude(vl, h, th));
      const double elam = t.lambda_rel_sigma * lam0;
      put("lambda", lam0 + gsl_ran_gaussian(rng.get(), elam), elam);
      // the weight's first moment consistent with it, lambda = 2 c0 z_cm / W: the dense column's
      // H/(2 phi) expanded by (c1/c0) Fr^p
      const double z0 = h / (2.0 * t.phi) *
                        (1.0 + t.c1 / t.c0 * std::pow(laws::froude(vl, h, th), t.p));
      const double ez = t.z_rel_sigma * z0;
      put("z_cm", z0 + gsl_ran_gaussian(rng.get(), ez), ez);
      s.profiles["z"] = {0.5, 1.5, 2.5};
      s.profiles["vx_z"] = {0.5 * vb, 0.8 * vl, vl};
      runs.push_back(std::move(s));
    }
  return runs;
}

/// A fresh temporary directory (removed by the caller if wanted).
inline std::filesystem::path temp_dir(const std::string& name) {
  auto p = std::filesystem::temp_directory_path() /
           ("chute_calib_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(p);
  std::filesystem::create_directories(p);
  return p;
}

/// Writes runs as run files in dir; returns their paths.
inline std::vector<std::string> write_runs(const std::vector<runfile::RunSummary>& runs,
                                           const std::filesystem::path& dir) {
  std::vector<std::string> paths;
  for (const auto& s : runs) {
    const auto p = (dir / (s.path + ".h5")).string();
    runfile::write_run_summary_file(p, s);
    paths.push_back(p);
  }
  return paths;
}

} // namespace chute::calibration::testing
