#pragma once
/// @file
/// @brief Predictions over an (H, theta) grid, the phase map, and the accuracy/cost benchmark.
#include <ostream>
#include <string>
#include <vector>

#include "chute/continuum/calibration.hpp"
#include "chute/continuum/prediction.hpp"

namespace chute::continuum {

/// "a:b:n" -> n evenly spaced values from a to b (n = 1: a). Throws InputError naming `key`.
std::vector<double> parse_range(const std::string& key, const std::string& text);

struct GridRequest {
  std::vector<double> holdups;
  std::vector<double> angles_deg;
  double width = 68.0;          // NaN: periodic
  std::string model = "lumped"; // lumped | transverse
  LumpedOptions lumped;
  TransverseOptions transverse;
};

struct GridResult {
  std::vector<Prediction> points;     // holdup-major: points[i * n_angles + j]
  std::vector<double> limiting_angle; // per holdup (rad; NaN: none below 89.9 deg)
};

/// Runs every point (lumped: the runaway limit is computed once per H and shared).
GridResult predict_grid(const Calibration& calib, const GridRequest& req);

void print_grid_table(std::ostream& os, const GridRequest& req, const GridResult& res);
void print_phase_map(std::ostream& os, const GridRequest& req, const GridResult& res);
void write_grid_json(std::ostream& os, const Calibration& calib, const GridRequest& req,
                     const GridResult& res);

/// Prints the accuracy-vs-cost tables (rtol sweep, grid sweep) and the timings of one lumped
/// prediction, a 9 x 36 lumped grid and one transverse prediction (docs/performance.md,
/// "Continuum models").
void run_benchmarks(std::ostream& os, const Calibration& calib);

} // namespace chute::continuum
