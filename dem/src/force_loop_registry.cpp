// The explicit list of compiled force-loop variants. To add an effect: write its sub-model
// header in dem/include/chute/dem/contact/, then add its rows here.
#include "chute/common/error.hpp"
#include "force_loop_passes.hpp"

namespace chute::dem {

namespace {

/// The grain-size rows of one contact model and wall layout: one size for all grains (the
/// default chute) or sizes read per grain.
template <class Tangential, bool SideWalls>
std::unique_ptr<ForceLoop>
sized(const ContactLaw<Tangential>& pair, const ContactLaw<Tangential>& wall,
      const std::optional<UniformGrain>& grain, const std::string& name) {
  if (grain)
    return std::make_unique<ForceLoopImpl<Tangential, SideWalls, true>>(pair, wall, *grain,
                                                                        name + "+uniform_grains");
  return std::make_unique<ForceLoopImpl<Tangential, SideWalls, false>>(pair, wall, UniformGrain{},
                                                                       name + "+sized_grains");
}

} // namespace

std::unique_ptr<ForceLoop> make_force_loop(const Scene& s, const DerivedContacts& c,
                                           const std::optional<UniformGrain>& grain_in) {
  // Friction anywhere needs the history variant for both contact types: one law, one history
  // layout. A contact type with mu = 0 then simply caps its tangential force at zero.
  const bool general = s.force_loop == "general";
  const bool friction = c.grain.mu > 0.0 || c.wall.mu > 0.0 || general;
  const bool walls = s.has_side_walls();
  const std::optional<UniformGrain> grain = general ? std::nullopt : grain_in;
  if (friction) {
    const ContactLaw<TangentialSpringCoulomb> pair{c.grain.normal(), c.grain.tangential()};
    const ContactLaw<TangentialSpringCoulomb> wall{c.wall.normal(), c.wall.tangential()};
    if (walls)
      return sized<TangentialSpringCoulomb, true>(pair, wall, grain,
                                                  "spring_dashpot+spring_coulomb+side_walls");
    return sized<TangentialSpringCoulomb, false>(pair, wall, grain,
                                                 "spring_dashpot+spring_coulomb+periodic_y");
  }
  const ContactLaw<NoTangential> pair{c.grain.normal(), {}};
  const ContactLaw<NoTangential> wall{c.wall.normal(), {}};
  if (walls)
    return sized<NoTangential, true>(pair, wall, grain, "spring_dashpot+frictionless+side_walls");
  return sized<NoTangential, false>(pair, wall, grain, "spring_dashpot+frictionless+periodic_y");
}

} // namespace chute::dem
