#pragma once
// No tangential force: frictionless contacts. No history, no torque; a scene whose grains and
// walls are all frictionless pays nothing for tangential springs or rotation.
#include "chute/dem/vec3.hpp"

namespace chute::dem {

struct NoTangential {
  static constexpr bool kHasHistory = false;
  static constexpr bool kHasTorque = false;
  static constexpr const char* kName = "none";

  CHUTE_INLINE Vec3 force(const Vec3&, const Vec3&, double, double, double, Vec3*,
                          double*) const noexcept {
    return {};
  }
  CHUTE_INLINE double elastic_energy(const Vec3&) const noexcept { return 0.0; }
};

} // namespace chute::dem
