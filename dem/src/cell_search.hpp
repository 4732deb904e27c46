#pragma once
// The pair search the neighbour list is made from (NeighbourList::rebuild, WideList::build): by
// cells, and the threads' parts joined in grain order, so the list does not depend on them.
#include <cstdint>
#include <vector>

#include <omp.h>

#include "chute/dem/neighbour_list.hpp"

namespace chute::dem {

/// Every pair j < i closer than r_i + r_j + skin at the positions p.x (wrapped into the box),
/// through each periodic image that is, once: grain i's partners are
/// entries[offsets[i], offsets[i + 1]), sorted by entry_less, with kx, ky the image in unwrapped
/// coordinates (PairEntry). `expected`: about how many entries (the last list's), to reserve.
/// Throws std::runtime_error when a transverse image index does not fit the entry.
///
/// With a sweep (WideList::build), the pairs that come that close at some point while each grain
/// i moves by lambda dx[i] e_x, lambda in [0, 1]: the separation's x component runs from
/// x_i - x_j to x_i - x_j + dx[i] - dx[j], and the pair is listed when the closest point of that
/// segment is within the cut-off. `reach` bounds |dx[i] - dx[j]| for every pair whose y and z
/// are within the cut-off, so the candidates lie within the cut-off plus reach in x.
struct Sweep {
  const double* dx = nullptr; ///< per grain; nullptr: no sweep
  double reach = 0;
};
void cell_search(const Particles& p, const Periodicity& box, double skin, int threads,
                 std::size_t expected, std::vector<std::uint32_t>& offsets,
                 std::vector<PairEntry>& entries, const Sweep& sweep = {});

/// For each grain m of `movers`, its pairs (m, k), k != m, within r_m + r_k + skin now (and the
/// few within 1e-9 more: WideList::select's exact test decides), through the images of the 3 x 3
/// columns around m, each as the higher grain's entry, as cell_search writes it; sorted by owner
/// and entry_less, each once. False when an image index does not fit the entry.
bool mover_search(const Particles& p, const Periodicity& box, double skin, int threads,
                  const std::vector<std::uint32_t>& movers, std::vector<WideList::Extra>& extras);

/// The list of grains [0, n) from `partners(i, mine)`, which writes grain i's entries to
/// mine[0, count) (growing it as needed) and returns the count. Threads take contiguous ranges
/// and their parts are joined in order, so the list is the serial one.
template <class Partners>
void collect_partners(std::size_t n, int threads, std::size_t expected, Partners&& partners,
                      std::vector<std::uint32_t>& offsets, std::vector<PairEntry>& entries) {
  threads = std::max(1, threads);
  offsets.assign(n + 1, 0);
  std::vector<std::vector<PairEntry>> parts(threads);
#pragma omp parallel num_threads(threads) if (threads > 1)
  {
    // Fewer threads than asked for (a thread limit): each takes every got-th part, so every
    // part is made whatever OpenMP gives.
    const int tid = threads > 1 ? omp_get_thread_num() : 0;
    const int got = threads > 1 ? omp_get_num_threads() : 1;
    std::vector<PairEntry> mine;
    for (int k = tid; k < threads; k += got) {
      const std::size_t i0 = n * k / threads, i1 = n * (k + 1) / threads;
      std::vector<PairEntry>& out = parts[k];
      out.reserve((expected + n) / threads + 16);
      for (std::size_t i = i0; i < i1; ++i) {
        const std::size_t count = partners(i, mine);
        offsets[i + 1] = static_cast<std::uint32_t>(count);
        out.insert(out.end(), mine.begin(), mine.begin() + std::ptrdiff_t(count));
      }
    }
  }
  for (std::size_t i = 0; i < n; ++i) offsets[i + 1] += offsets[i];
  entries.clear();
  if (threads == 1) {
    entries = std::move(parts[0]); // no second copy of the list at the peak
  } else {
    entries.reserve(offsets[n]);
    for (auto& part : parts) {
      entries.insert(entries.end(), part.begin(), part.end());
      std::vector<PairEntry>().swap(part);
    }
  }
}

} // namespace chute::dem
