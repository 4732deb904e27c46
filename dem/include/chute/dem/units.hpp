#pragma once
// Units: D = 1 (grain diameter), m = 1 (grain mass, so rho = 6/pi), g = 1; time in sqrt(D/g).
// Angles are radians inside the code; any degree value is named *_deg and converted here.
#include <numbers>

namespace chute::dem {
inline constexpr double kPi = std::numbers::pi;
constexpr double deg_to_rad(double deg) noexcept { return deg * kPi / 180.0; }
constexpr double rad_to_deg(double rad) noexcept { return rad * 180.0 / kPi; }
/// Moment of inertia factor of a solid sphere, I = K m R^2 with K = 2/5 (I = m D^2 / 10).
inline constexpr double kInertiaFactor = 0.4;
} // namespace chute::dem
