#include "chute/dem/particles.hpp"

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

} // namespace chute::dem
