#pragma once
// Grain state, structure of arrays. Radius and mass are per grain so polydisperse scenes can
// follow; the default chute is monodisperse (D = 1, m = 1).
#include <cstdint>
#include <optional>
#include <vector>

#include "chute/dem/vec3.hpp"

namespace chute::dem {

struct Particles {
  std::vector<Vec3> x;              ///< position (x and periodic y wrapped at list rebuilds)
  std::vector<Vec3> v;              ///< velocity
  std::vector<Vec3> w;              ///< angular velocity
  std::vector<Vec3> f;              ///< force (gravity included)
  std::vector<Vec3> t;              ///< torque
  std::vector<double> r;            ///< radius
  std::vector<double> m;            ///< mass
  std::vector<double> inv_m, inv_i; ///< 1/m, 1/I with I = (2/5) m r^2
  std::vector<std::int64_t> id;
  std::vector<std::int32_t> img_x, img_y; ///< periodic images crossed (unwrapped = x + img L)

  std::size_t size() const noexcept { return x.size(); }
  /// Appends a solid sphere of radius r and mass m at rest.
  void add(std::int64_t id_, const Vec3& pos, double radius, double mass, const Vec3& vel = {});
};

/// The radius and mass every grain of a bed shares, with the inverses the integrator uses.
struct UniformGrain {
  double r = 0, m = 0, inv_m = 0, inv_i = 0;
};
/// The shared grain when all grains have bitwise the same r, m, 1/m and 1/I (the default chute,
/// or a monodisperse data file); none for an empty or polydisperse bed. A force loop for a
/// uniform bed holds these in registers instead of loading four numbers per contact, with the
/// same bits, since it computes with the very values it would have loaded.
std::optional<UniformGrain> uniform_grain(const Particles& p) noexcept;

} // namespace chute::dem
