#pragma once
// Where glibc takes large arrays from, fixed. By default it raises its mmap threshold to the
// size of every mmapped block it frees (up to 32 MB), so which per-grain arrays come from the
// heap, whose freed pages stay resident, depends on the order of earlier frees: at 1e6 grains a
// run with list rebuilds peaked at 412 or 444 MB depending only on the order of a rebuild's
// temporary arrays. Fixed at 1 MiB: larger arrays always from mmap (returned when freed; 388 MB
// there), smaller ones from the heap, where they start at staggered offsets rather than all at
// the same offset in a page (the bench scene, 10^4 grains, pinned A/B against glibc's default:
// 1.015-1.017x at 1 MiB, 0.990x at 128 KiB, which takes them all from mmap; session 12). Called
// once by each main.
#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace chute {

inline void fix_mmap_threshold() noexcept {
#if defined(__GLIBC__)
  mallopt(M_MMAP_THRESHOLD, 1 << 20); // setting it also stops glibc's rise
#endif
}

} // namespace chute
