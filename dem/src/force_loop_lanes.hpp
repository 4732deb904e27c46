#pragma once
// The force loop's lane buffers (ContactBatch): per thread, the touching contacts of one block
// of grains as a structure of arrays, filled by the passes of force_loop_passes.hpp.
#include <cstddef>
#include <cstdint>
#include <vector>

namespace chute::dem {

/// One thread's lane buffers: the touching contacts of a block of grains as a structure of
/// arrays, so the contact law runs over them in one loop the compiler vectorises (the law is
/// branch-free). Columns of `capacity` lanes each, `stride` apart, in one allocation.
struct ContactBatch {
  // clang-format off
  enum Col : std::size_t {
    kDx, kDy, kDz, kOverlap, kRi, kRj, kMi, kMj, // d_ij (a wall's normal), a wall's overlap, bodies
    kVx, kVy, kVz, kAx, kAy, kAz,                // v_i - v_j and R_i w_i + R_j w_j
    kHx, kHy, kHz,                               // tangential history, in and out
    kFx, kFy, kFz, kTix, kTiy, kTiz, kTjx, kTjy, kTjz, // force on i, torques on i and j
    kDelta, kElasticN, kElasticT, kDiss,         // for measured steps only
    kColumns
  };
  // clang-format on
  std::size_t capacity = 0, stride = 0;
  std::vector<double> data;
  /// Whose contact a lane is: list entry (or wall) and grains i and j. One record, not three
  /// columns: pass 1 writes it for every entry through one pointer (registers are short there).
  struct Lane {
    std::uint32_t entry, i, j;
  };
  std::vector<Lane> lane;

  void reserve(std::size_t cap) {
    if (cap <= capacity) return;
    capacity = cap;
    // Columns a power of two apart would share cache sets (30 of them are live in the kernel
    // loop): skew each by one cache line.
    stride = (cap + 7) / 8 * 8 + 8;
    data.assign(kColumns * stride, 0.0);
    lane.assign(cap, Lane{});
  }
  double* col(Col c) noexcept { return data.data() + c * stride; }
};

} // namespace chute::dem
