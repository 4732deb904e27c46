#include "chute/dem/particles.hpp"

#include <cstring>

#include "chute/dem/units.hpp"

namespace chute::dem {

void Particles::add(std::int64_t id_, const Vec3& pos, double radius, double mass,
                    const Vec3& vel) {
  x.push_back(pos);
  v.push_back(vel);
  w.emplace_back();
  f.emplace_back();
  t.emplace_back();
  r.push_back(radius);
  m.push_back(mass);
  inv_m.push_back(1.0 / mass);
  inv_i.push_back(1.0 / (kInertiaFactor * mass * radius * radius));
  id.push_back(id_);
  img_x.push_back(0);
  img_y.push_back(0);
}

std::optional<UniformGrain> uniform_grain(const Particles& p) noexcept {
  if (p.size() == 0) return std::nullopt;
  const UniformGrain g{p.r[0], p.m[0], p.inv_m[0], p.inv_i[0]};
  // Bitwise equality (not ==, which would merge -0 and 0 and never match a NaN).
  const auto same = [](double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; };
  for (std::size_t i = 1; i < p.size(); ++i)
    if (!same(p.r[i], g.r) || !same(p.m[i], g.m) || !same(p.inv_m[i], g.inv_m) ||
        !same(p.inv_i[i], g.inv_i))
      return std::nullopt;
  return g;
}

} // namespace chute::dem
