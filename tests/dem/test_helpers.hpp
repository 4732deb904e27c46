#pragma once
// Small scenes for tests: the default scene with overrides.
#include <string>
#include <vector>

#include "chute/dem/scene.hpp"
#include "chute/dem/simulation.hpp"

namespace chute::test {

inline dem::Scene scene(std::vector<std::string> sets) { return dem::default_scene(sets); }

/// A periodic (x and y) box of side `side` with no side walls.
inline std::vector<std::string> small_box(double side, double holdup, double angle_deg) {
  return {"geometry.length=" + std::to_string(side), "geometry.width=\"periodic\"",
          "geometry.y_period=" + std::to_string(side), "geometry.holdup=" + std::to_string(holdup),
          "geometry.angle_deg=" + std::to_string(angle_deg), "run.threads=1"};
}

inline std::vector<std::string> operator+(std::vector<std::string> a,
                                          const std::vector<std::string>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

} // namespace chute::test
