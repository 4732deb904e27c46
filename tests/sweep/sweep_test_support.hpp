#pragma once
// Helpers for the sweep tests: scratch directories and synthetic run files of known content.
#include <unistd.h>

#include <filesystem>
#include <string>

#include "chute/runfile/summary.hpp"

namespace chute::test {

inline std::filesystem::path sweep_scratch(const std::string& name) {
  const auto d = std::filesystem::temp_directory_path() /
                 ("chute_test_sweep_" + std::to_string(::getpid()) + "_" + name);
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

/// A run summary with known numbers: V_L = 10 h + a, mu_b = 0.3 (no stderr), state given.
inline runfile::RunSummary synthetic_summary(double holdup, double angle_deg,
                                             const std::string& state = "steady") {
  runfile::RunSummary s;
  s.state = state;
  s.steady = state == "steady";
  s.steady_since = s.steady ? 120.5 : std::numeric_limits<double>::quiet_NaN();
  s.regime = s.steady ? "SR" : "not steady";
  s.duration = 500.0;
  s.holdup = holdup;
  s.angle_deg = angle_deg;
  s.length = 20;
  s.width = 68;
  s.grain_friction = 0.33;
  s.wall_friction = 0.593;
  s.stiffness = 2e5;
  s.scalars["V_L"] = {10 * holdup + angle_deg, 0.01 * holdup};
  s.scalars["mu_b"] = {0.3, std::numeric_limits<double>::quiet_NaN()};
  s.profiles["z"] = {0.5, 1.5};
  s.profiles["phi_z"] = {0.6, 0.5};
  return s;
}

} // namespace chute::test
