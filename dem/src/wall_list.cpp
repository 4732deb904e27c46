#include "chute/dem/wall_list.hpp"

#include <algorithm>
#include <numeric>

namespace chute::dem {

void WallList::remake(const Particles& p, const std::vector<Vec3>& x, double W, int walls,
                      double reach, bool history) {
  for (int w = 0; w < 3; ++w) {
    std::vector<std::uint32_t> next;
    if (w < walls)
      for (std::size_t i = 0; i < x.size(); ++i)
        if (!(wall_overlap(w, x[i], p.r[i], W) <= -reach)) next.push_back(std::uint32_t(i));
    std::vector<Vec3> carried;
    if (history) {
      // Both lists ascending: one merge.
      carried.assign(next.size(), Vec3{});
      const std::vector<std::uint32_t>& old = grain[w];
      const bool had = spring[w].size() == old.size();
      for (std::size_t a = 0, b = 0; had && a < old.size() && b < next.size();) {
        if (old[a] < next[b])
          ++a;
        else if (next[b] < old[a])
          ++b;
        else
          carried[b++] = spring[w][a++];
      }
    }
    grain[w] = std::move(next);
    spring[w] = std::move(carried);
  }
}

const Vec3* WallList::find(int w, std::uint32_t i) const noexcept {
  const auto& g = grain[w];
  const auto it = std::lower_bound(g.begin(), g.end(), i);
  if (it == g.end() || *it != i || spring[w].size() != g.size()) return nullptr;
  return &spring[w][std::size_t(it - g.begin())];
}

Vec3* WallList::find(int w, std::uint32_t i) noexcept {
  return const_cast<Vec3*>(static_cast<const WallList&>(*this).find(w, i));
}

void WallList::relabel(const std::vector<std::uint32_t>& new_of) {
  for (int w = 0; w < 3; ++w) {
    std::vector<std::uint32_t>& g = grain[w];
    const bool history = spring[w].size() == g.size();
    std::vector<std::uint32_t> order(g.size());
    std::iota(order.begin(), order.end(), 0u);
    std::sort(order.begin(), order.end(),
              [&](std::uint32_t a, std::uint32_t b) { return new_of[g[a]] < new_of[g[b]]; });
    std::vector<std::uint32_t> ng(g.size());
    std::vector<Vec3> ns(history ? g.size() : 0);
    for (std::size_t k = 0; k < order.size(); ++k) {
      ng[k] = new_of[g[order[k]]];
      if (history) ns[k] = spring[w][order[k]];
    }
    g = std::move(ng);
    if (history) spring[w] = std::move(ns);
  }
}

} // namespace chute::dem
