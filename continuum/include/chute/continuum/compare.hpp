#pragma once
/// @file
/// @brief The fit-and-compare suite: DEM run summaries against model predictions.
///
/// Per steady run: V_L (required), V_b and mu_b (when the run has them; V_w, mu_w and lambda
/// too with CompareOptions::wall_metrics) and the transverse
/// profile vx_y(y) (when the run has one and side walls), each with a relative error
/// |model - DEM| / |DEM| (profile: RMS(model - DEM) / RMS(DEM) at the DEM's y, model linearly
/// interpolated); a run passes when every error is within the tolerance. Uses only the inline
/// parts of RunSummary, so this library does not link the HDF5 reader (the CLI reads the files).
#include <map>
#include <string>
#include <vector>

#include "chute/continuum/calibration.hpp"
#include "chute/continuum/prediction.hpp"
#include "chute/runfile/summary.hpp"

namespace chute::continuum {

struct Metric {
  std::string key; // V_L, V_b, mu_b, [V_w, mu_w, lambda,] profile_vx_y, [t50, t90]
  double dem = kNaN, dem_stderr = kNaN, model = kNaN, rel_error = kNaN;
  bool pass = false;
};

struct RunComparison {
  std::string path;
  std::string outcome; // pass | fail | skipped
  std::string reason;  // why skipped or failed
  double holdup = kNaN, angle_deg = kNaN, width = kNaN;
  std::string model_status;
  std::vector<Metric> metrics;
  std::vector<std::string> notes; // what was not compared and why (not a failure)
  /// With CompareOptions::keep_curves: what the metrics were computed from, for figures. The
  /// spin-up at up to kCurvePoints of the DEM's sample times (V_L(t) from rest, DEM and lumped
  /// model); the transverse profiles, each at its own y.
  struct Curves {
    std::vector<double> t, v_l_dem, v_l_model;
    std::vector<double> y_dem, vx_dem, y_model, vx_model;
  } curves;
};

/// Most spin-up samples kept in RunComparison::curves (evenly thinned from the DEM's series).
inline constexpr std::size_t kCurvePoints = 240;

struct CompareOptions {
  double tolerance = 0.25;
  /// Per-metric tolerances (key as in Metric::key) that replace `tolerance` for that metric.
  std::map<std::string, double> tolerance_for;
  /// Also compare the side-wall terms V_w, mu_w and lambda (when the run and the model have them).
  bool wall_metrics = false;
  /// Also compare the spin-up from rest (metrics t50, t90: the first time V_L reaches 50 % and
  /// 90 % of its steady value), the lumped model against the run's V_L(t), when one is given.
  bool spin_up = false;
  bool include_unsteady = false; // compare finished, not-steady runs too (marked in `reason`)
  bool keep_curves = false;      // fill RunComparison::curves
  std::string model = "lumped";  // for V_L, V_b, mu_b; the profile always uses the transverse model
  TransverseOptions transverse;
  LumpedOptions lumped;
};

RunComparison compare_run(const Calibration& calib, const chute::runfile::RunSummary& run,
                          const CompareOptions& opt,
                          const chute::runfile::SpinUpSeries* spin_up = nullptr);

/// RMS(model - dem) / RMS(dem) with the model profile interpolated at the DEM's y.
double profile_rms_relative(const std::vector<double>& y_model, const std::vector<double>& v_model,
                            const std::vector<double>& y_dem, const std::vector<double>& v_dem);

} // namespace chute::continuum
