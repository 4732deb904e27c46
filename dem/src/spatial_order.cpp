#include "chute/dem/spatial_order.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>
#include <stdexcept>

#include "chute/dem/simulation.hpp"

namespace chute::dem {
namespace {

/// v[k] = v[from[k]] for every k, in place (following the permutation's cycles), so a
/// renumbering holds no second copy of any array; `from` is returned as it came (its entries
/// are marked with the top bit while they are followed). An array the state does not carry
/// (empty: e.g. no history) is left alone.
template <class T>
void permute(std::vector<T>& v, std::vector<std::uint32_t>& from) {
  if (v.size() != from.size()) return;
  constexpr std::uint32_t kDone = 0x80000000u;
  if (from.size() > kDone) throw std::length_error("spatial order: more than 2^31 items");
  for (std::size_t k = 0; k < from.size(); ++k) {
    if (from[k] & kDone) continue;
    const T first = v[k];
    std::size_t at = k;
    for (;;) {
      const std::uint32_t src = from[at];
      from[at] |= kDone;
      if (src == k) {
        v[at] = first;
        break;
      }
      v[at] = v[src];
      at = src;
    }
  }
  for (auto& f : from) f &= ~kDone;
}

} // namespace

double mean_partner_distance(const NeighbourList& nl) noexcept {
  if (nl.entries.empty()) return 0.0;
  double sum = 0.0;
  for (std::size_t i = 0; i + 1 < nl.offsets.size(); ++i)
    for (std::uint32_t e = nl.offsets[i]; e < nl.offsets[i + 1]; ++e)
      sum += double(i) - double(nl.entries[e].j);
  return sum / double(nl.entries.size());
}

double slab_grains(std::size_t n, const Periodicity& box, double cell) noexcept {
  const double major = std::max(box.length, box.width);
  return double(n) / std::max(1.0, std::floor(major / cell));
}

bool spatial_order_due(const EngineState& s, const Periodicity& box, double skin) noexcept {
  const std::size_t n = s.particles.size();
  if (n < kSpatialOrderMinGrains) return false;
  if (s.list.offsets.size() != n + 1) return true; // no list yet: the first rebuild
  const double cell = NeighbourList::cell_size(s.particles, skin);
  return mean_partner_distance(s.list) > slab_grains(n, box, cell);
}

void spatial_order(EngineState& s, const Periodicity& box, double skin) {
  Particles& p = s.particles;
  const std::size_t n = p.size();
  const double cell = NeighbourList::cell_size(p, skin);
  const bool x_major = box.length >= box.width;
  // Cells as the list makes them (positions may sit a little outside the box between
  // rebuilds: floor, no wrap, is enough for an order). The grains' numbers are sorted by
  // their cells, read from one small array: a renumbering holds a few bytes per grain and
  // per list entry besides the state, so it does not raise the run's peak memory.
  std::vector<std::array<std::int32_t, 3>> cells(n);
  for (std::size_t i = 0; i < n; ++i) {
    const auto c = [&](double u) {
      const double f = std::floor(u / cell); // NaN (a grain the tripwire will report): first
      return static_cast<std::int32_t>(!(f >= -2e9) ? -2e9 : std::min(f, 2e9));
    };
    const std::int32_t cx = c(p.x[i].x), cy = c(p.x[i].y), cz = c(p.x[i].z);
    cells[i] = {x_major ? cx : cy, x_major ? cy : cx, cz};
  }
  std::vector<std::uint32_t> old_of(n), new_of(n);
  std::iota(old_of.begin(), old_of.end(), 0u);
  std::sort(old_of.begin(), old_of.end(), [&](std::uint32_t u, std::uint32_t v) {
    return cells[u] != cells[v] ? cells[u] < cells[v] : u < v;
  });
  std::vector<std::array<std::int32_t, 3>>().swap(cells);
  for (std::size_t k = 0; k < n; ++k) new_of[old_of[k]] = std::uint32_t(k);

  relabel_pairs(s.list, new_of);
  s.list.wide.clear(); // its grain numbers are the old ones: made anew at the rebuild
  s.walls.relabel(new_of);
  std::vector<std::uint32_t>().swap(new_of);
  permute(s.list.x_at_rebuild, old_of);

  permute(p.x, old_of);
  permute(p.v, old_of);
  permute(p.w, old_of);
  permute(p.f, old_of);
  permute(p.t, old_of);
  permute(p.r, old_of);
  permute(p.m, old_of);
  permute(p.inv_m, old_of);
  permute(p.inv_i, old_of);
  permute(p.id, old_of);
  permute(p.img_x, old_of);
  permute(p.img_y, old_of);
}

void relabel_pairs(NeighbourList& nl, const std::vector<std::uint32_t>& new_of) {
  const std::size_t n = new_of.size();
  if (nl.offsets.size() == n + 1) {
    const bool history = nl.history.size() == nl.entries.size();
    const std::size_t m = nl.entries.size();
    std::vector<std::uint32_t> owner(m);
    for (std::size_t i = 0; i < n; ++i)
      for (std::uint32_t e = nl.offsets[i]; e < nl.offsets[i + 1]; ++e) {
        PairEntry& en = nl.entries[e];
        const std::uint32_t a = new_of[i], b = new_of[en.j];
        if (a > b) {
          owner[e] = a;
          en.j = b;
        } else { // seen from the other grain: j at x_j + s means i at x_i - s; xi_ji = -xi_ij
          owner[e] = b;
          en.j = a;
          en.sx = std::int8_t(-en.sx);
          en.sy = std::int8_t(-en.sy);
          en.kx = -en.kx;
          en.ky = std::int16_t(-en.ky);
          if (history) nl.history[e] = -nl.history[e];
        }
      }
    std::vector<std::uint32_t> from(m); // new slot k holds old entry from[k]
    std::iota(from.begin(), from.end(), 0u);
    std::sort(from.begin(), from.end(), [&](std::uint32_t u, std::uint32_t v) {
      return owner[u] != owner[v] ? owner[u] < owner[v] : entry_less(nl.entries[u], nl.entries[v]);
    });
    std::fill(nl.offsets.begin(), nl.offsets.end(), 0u);
    for (std::size_t e = 0; e < m; ++e) ++nl.offsets[owner[e] + 1];
    for (std::size_t i = 0; i < n; ++i) nl.offsets[i + 1] += nl.offsets[i];
    std::vector<std::uint32_t>().swap(owner);
    permute(nl.entries, from);
    if (history) permute(nl.history, from);
  }
}

} // namespace chute::dem
