#pragma once
// Grains numbered in the order of where they are, so that neighbours have nearby numbers: the
// force loop then finds a grain's partners in the cache lines it has just used, and a thread's
// range of grains is a slab of the channel whose boundary with the next range is small (the
// partners beyond a range are read from another core's cache every step). LAMMPS's
// `atom_modify sort` serves the first purpose; here both matter, the second most.
#include "chute/dem/neighbour_list.hpp"

namespace chute::dem {

struct EngineState;

/// Below this many grains the whole state sits in a core's cache and the order does not matter:
/// the grains keep the numbers they came with.
inline constexpr std::size_t kSpatialOrderMinGrains = 2048;

/// The mean of i - j over the list's entries (i lists j < i): how far apart partners are.
double mean_partner_distance(const NeighbourList& nl) noexcept;

/// The numbering's ideal partner distance scale: the grains in one slab of cells across the
/// box's longest horizontal axis (n / cells along it).
double slab_grains(std::size_t n, const Periodicity& box, double cell) noexcept;

/// True when the grains should be renumbered before the list is rebuilt: at least
/// kSpatialOrderMinGrains grains, and either no list yet or partners more than a slab apart on
/// average (the order has decayed: about three times the distance just after a renumbering).
/// Depends on the state alone, so a resumed run renumbers at the same steps.
bool spatial_order_due(const EngineState& s, const Periodicity& box, double skin) noexcept;

/// Renumbers the grains by cell: along the longest horizontal axis slowest, then the other,
/// then height (the cell of the list, 2 r_max + skin). Every per-grain array moves with its
/// grain (ids kept); the list is carried into the new numbering (relabel_pairs()), so the
/// rebuild that must follow keeps every spring. Deterministic: the key ends with the old number.
void spatial_order(EngineState& s, const Periodicity& box, double skin);

/// The list with grain i numbered new_of[i], each pair owned by its higher number: every entry
/// is relabelled where it stands, turned round when the other grain now owns it (seen from the
/// other side: image shifts and tangential spring negated), then the entries and springs are
/// put in order by one permutation, applied in place. The identity turns round a list whose
/// pairs are listed by their lower grain (checkpoints written before the order was reversed).
void relabel_pairs(NeighbourList& nl, const std::vector<std::uint32_t>& new_of);

} // namespace chute::dem
