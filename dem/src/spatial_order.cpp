#include "chute/dem/spatial_order.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "chute/dem/simulation.hpp"

namespace chute::dem {
namespace {

template <class T>
void permute(std::vector<T>& v, const std::vector<std::uint32_t>& old_of) {
  if (v.size() != old_of.size()) return; // an array the state does not carry (e.g. no history)
  std::vector<T> out(v.size());
  for (std::size_t k = 0; k < old_of.size(); ++k) out[k] = v[old_of[k]];
  v.swap(out);
}

} // namespace

double mean_partner_distance(const NeighbourList& nl) noexcept {
  if (nl.entries.empty()) return 0.0;
  double sum = 0.0;
  for (std::size_t i = 0; i + 1 < nl.offsets.size(); ++i)
    for (std::uint32_t e = nl.offsets[i]; e < nl.offsets[i + 1]; ++e)
      sum += double(nl.entries[e].j) - double(i);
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
  // rebuilds: floor, no wrap, is enough for an order).
  struct Key {
    std::int64_t a, b, c;
    std::uint32_t i;
  };
  std::vector<Key> keys(n);
  for (std::size_t i = 0; i < n; ++i) {
    const auto c = [&](double u) { return static_cast<std::int64_t>(std::floor(u / cell)); };
    const std::int64_t cx = c(p.x[i].x), cy = c(p.x[i].y), cz = c(p.x[i].z);
    keys[i] = {x_major ? cx : cy, x_major ? cy : cx, cz, std::uint32_t(i)};
  }
  std::sort(keys.begin(), keys.end(), [](const Key& u, const Key& v) {
    return std::tie(u.a, u.b, u.c, u.i) < std::tie(v.a, v.b, v.c, v.i);
  });
  std::vector<std::uint32_t> old_of(n), new_of(n);
  for (std::size_t k = 0; k < n; ++k) {
    old_of[k] = keys[k].i;
    new_of[keys[k].i] = std::uint32_t(k);
  }

  // The list in the new numbering, each pair owned by its lower number.
  NeighbourList& nl = s.list;
  if (nl.offsets.size() == n + 1) {
    const bool history = nl.history.size() == nl.entries.size();
    struct Moved {
      std::uint32_t owner;
      PairEntry e;
      Vec3 h;
    };
    std::vector<Moved> moved;
    moved.reserve(nl.entries.size());
    for (std::size_t i = 0; i < n; ++i)
      for (std::uint32_t e = nl.offsets[i]; e < nl.offsets[i + 1]; ++e) {
        PairEntry en = nl.entries[e];
        const Vec3 h = history ? nl.history[e] : Vec3{};
        const std::uint32_t a = new_of[i], b = new_of[en.j];
        if (a < b) {
          en.j = b;
          moved.push_back({a, en, h});
        } else { // seen from the other grain: j at x_j + s means i at x_i - s; xi_ji = -xi_ij
          en.j = a;
          en.sx = std::int8_t(-en.sx);
          en.sy = std::int8_t(-en.sy);
          en.kx = -en.kx;
          en.ky = std::int16_t(-en.ky);
          moved.push_back({b, en, -h});
        }
      }
    std::sort(moved.begin(), moved.end(), [](const Moved& u, const Moved& v) {
      return u.owner != v.owner ? u.owner < v.owner : entry_less(u.e, v.e);
    });
    std::vector<std::uint32_t> offsets(n + 1, 0);
    for (const Moved& m : moved) ++offsets[m.owner + 1];
    for (std::size_t i = 0; i < n; ++i) offsets[i + 1] += offsets[i];
    for (std::size_t k = 0; k < moved.size(); ++k) {
      nl.entries[k] = moved[k].e;
      if (history) nl.history[k] = moved[k].h;
    }
    nl.offsets.swap(offsets);
  }
  permute(nl.x_at_rebuild, old_of);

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
  for (auto& h : s.wall_history) permute(h, old_of);
}

} // namespace chute::dem
