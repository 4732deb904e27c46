// The explicit list of compiled force-loop variants. To add an effect: write its sub-model
// header in dem/include/chute/dem/contact/, then add its rows here.
#include "chute/common/error.hpp"
#include "force_loop.hpp"

namespace chute::dem {

std::unique_ptr<ForceLoop> make_force_loop(const Scene& s, const DerivedContacts& c) {
  // Friction anywhere needs the history variant for both contact types: one law, one history
  // layout. A contact type with mu = 0 then simply caps its tangential force at zero.
  const bool friction = c.grain.mu > 0.0 || c.wall.mu > 0.0 || s.force_loop == "general";
  const bool walls = s.has_side_walls();
  if (friction) {
    const ContactLaw<TangentialSpringCoulomb> pair{c.grain.normal(), c.grain.tangential()};
    const ContactLaw<TangentialSpringCoulomb> wall{c.wall.normal(), c.wall.tangential()};
    if (walls)
      return std::make_unique<ForceLoopImpl<TangentialSpringCoulomb, true>>(
          pair, wall, "spring_dashpot+spring_coulomb+side_walls");
    return std::make_unique<ForceLoopImpl<TangentialSpringCoulomb, false>>(
        pair, wall, "spring_dashpot+spring_coulomb+periodic_y");
  }
  const ContactLaw<NoTangential> pair{c.grain.normal(), {}};
  const ContactLaw<NoTangential> wall{c.wall.normal(), {}};
  if (walls)
    return std::make_unique<ForceLoopImpl<NoTangential, true>>(pair, wall,
                                                               "spring_dashpot+frictionless+side_walls");
  return std::make_unique<ForceLoopImpl<NoTangential, false>>(pair, wall,
                                                              "spring_dashpot+frictionless+periodic_y");
}

} // namespace chute::dem
