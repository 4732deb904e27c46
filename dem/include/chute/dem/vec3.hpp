#pragma once
// A plain 3-vector: the hot loops use it by value; no expression templates, no alignment tricks.
#include <cmath>

// Forces inlining into the force loop's per-ISA clones (dem/src/force_loop_passes.hpp), where GCC
// would otherwise refuse to inline a function compiled for another target.
#if defined(__GNUC__)
#define CHUTE_INLINE __attribute__((always_inline)) inline
#else
#define CHUTE_INLINE inline
#endif

namespace chute::dem {

struct Vec3 {
  double x = 0.0, y = 0.0, z = 0.0;

  CHUTE_INLINE constexpr Vec3& operator+=(const Vec3& o) noexcept {
    x += o.x, y += o.y, z += o.z;
    return *this;
  }
  CHUTE_INLINE constexpr Vec3& operator-=(const Vec3& o) noexcept {
    x -= o.x, y -= o.y, z -= o.z;
    return *this;
  }
  CHUTE_INLINE constexpr Vec3& operator*=(double s) noexcept {
    x *= s, y *= s, z *= s;
    return *this;
  }
};

CHUTE_INLINE constexpr Vec3 operator+(Vec3 a, const Vec3& b) noexcept {
  return a += b;
}
CHUTE_INLINE constexpr Vec3 operator-(Vec3 a, const Vec3& b) noexcept {
  return a -= b;
}
CHUTE_INLINE constexpr Vec3 operator-(const Vec3& a) noexcept {
  return {-a.x, -a.y, -a.z};
}
CHUTE_INLINE constexpr Vec3 operator*(double s, Vec3 a) noexcept {
  return a *= s;
}
CHUTE_INLINE constexpr Vec3 operator*(Vec3 a, double s) noexcept {
  return a *= s;
}
CHUTE_INLINE constexpr double dot(const Vec3& a, const Vec3& b) noexcept {
  return a.x * b.x + a.y * b.y + a.z * b.z;
}
CHUTE_INLINE constexpr Vec3 cross(const Vec3& a, const Vec3& b) noexcept {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
CHUTE_INLINE constexpr double norm2(const Vec3& a) noexcept {
  return dot(a, a);
}
CHUTE_INLINE double norm(const Vec3& a) noexcept {
  return std::sqrt(dot(a, a));
}

} // namespace chute::dem
