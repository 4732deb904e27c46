#pragma once
// Large arrays from mmap, always. glibc raises its mmap threshold to the size of every mmapped
// block it frees (up to 32 MB), so after the first freed per-grain array, arrays of a few MB
// come from the heap, whose freed pages stay resident: at 1e6 grains a run with list rebuilds
// peaked at 412-444 MB that way (which one depended on the order of a rebuild's temporary
// arrays), 388 MB with the threshold fixed at its default. Called once by each main.
#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace chute {

inline void fix_mmap_threshold() noexcept {
#if defined(__GLIBC__)
  mallopt(M_MMAP_THRESHOLD, 128 * 1024); // glibc's initial value; setting it stops the rise
#endif
}

} // namespace chute
