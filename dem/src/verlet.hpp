#pragma once
// The pieces of velocity Verlet that the step and the force loop share (HalfKick, Drift), each
// defined once so both give the same bits.
#include <algorithm>
#include <cstddef>
#include <cstdint>

#include "chute/dem/particles.hpp"
#include "chute/dem/simulation.hpp"
#include "chute/dem/vec3.hpp"
#include "near_list.hpp"

namespace chute::dem {

/// A half kick of velocity Verlet, v += (h/m) F and, with torques, w += (h/I) T. The one
/// definition: Simulation::step's first half and the force loop's second half (done on each
/// thread's grains as soon as their forces are complete) both call it.
struct HalfKick {
  double h = 0;          ///< dt/2
  double hm = 0, hw = 0; ///< h/m and h/I when every grain has the same (UniformGrain)
  /// `Kicks` half kicks in a row (2: this step's second and the next step's first, the same
  /// operations as one at a time), kept in registers and stored once: a store of v as three
  /// doubles read back at once by the drift stalls store forwarding. Returns the new v.
  template <bool Spin, bool Uniform, int Kicks = 1>
  CHUTE_INLINE Vec3 apply(Particles& p, std::size_t i) const noexcept {
    const double cm = Uniform ? hm : h * p.inv_m[i];
    const Vec3 f = p.f[i];
    Vec3 v = p.v[i];
    for (int k = 0; k < Kicks; ++k) v += cm * f;
    p.v[i] = v;
    if constexpr (Spin) {
      const double cw = Uniform ? hw : h * p.inv_i[i];
      const Vec3 t = p.t[i];
      Vec3 w = p.w[i];
      for (int k = 0; k < Kicks; ++k) w += cw * t;
      p.w[i] = w;
    }
    return v;
  }
};

/// The drift of velocity Verlet, x += dt v, and its bounds (DriftBounds) from the list's rebuild
/// positions x0 (none: null) and, with `near`, from where the near list was made. The one
/// definition: Simulation::step's first half and the force loop's opening of the next step
/// (ForceLoopContext::open_next) both call it.
struct Drift {
  double dt = 0;
  const Vec3* x0 = nullptr;
  const NearList* near = nullptr;
  const std::uint16_t* slab = nullptr; ///< each grain's drift cell at the rebuild (DriftBounds)
  CHUTE_INLINE void apply(Particles& p, std::size_t i, const Vec3& v,
                          DriftBounds& b) const noexcept {
    p.x[i] += dt * v;
    if (x0) {
      const Vec3 d = p.x[i] - x0[i];
      b.lo = std::min(b.lo, d.x);
      b.hi = std::max(b.hi, d.x);
      if (slab) {
        const int s = slab[i];
        b.slab_lo[s] = std::min(b.slab_lo[s], d.x);
        b.slab_hi[s] = std::max(b.slab_hi[s], d.x);
      }
      b.yz2 = std::max(b.yz2, d.y * d.y + d.z * d.z);
      if (near) {
        const Vec3 e = near->since_near(d, i);
        b.near_lo = std::min(b.near_lo, e.x);
        b.near_hi = std::max(b.near_hi, e.x);
        b.near_yz2 = std::max(b.near_yz2, e.y * e.y + e.z * e.z);
      }
    }
  }
};

} // namespace chute::dem
