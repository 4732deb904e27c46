#pragma once
// The DEM engine of the confined chute: grains between a flat base (z = 0) and two flat side
// walls (y = 0, W) or periodic in y, periodic in x, open at the top, gravity g(sin th, 0, -cos th).
// Velocity Verlet with half-step velocities, spin included. The force loop is one compiled
// variant chosen at setup for the scene's effects (friction/history, side walls, grain sizes).
#include <algorithm>
#include <array>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "chute/dem/contact/coefficients.hpp"
#include "chute/dem/neighbour_list.hpp"
#include "chute/dem/particles.hpp"
#include "chute/dem/scene.hpp"
#include "chute/dem/wall_list.hpp"

namespace chute::dem {

/// What one force evaluation measured (only when asked: a measuring step costs more).
struct StepTally {
  std::array<Vec3, 3> wall_force{}; ///< force exerted BY the grains ON base, wall y=0, wall y=W
  std::size_t pair_contacts = 0, wall_contacts = 0;
  double max_overlap = 0;    ///< largest overlap [D], pairs and walls
  double elastic_energy = 0; ///< normal + tangential springs
  /// Contacts whose tangential spring is not exact in elastic_energy, and their share of it:
  /// 0 for chute's own steps; an imported run's frames may not hold every spring exactly
  /// (lammps_import.cpp: taken at a bound, or left out).
  std::size_t springs_inexact = 0;
  double elastic_inexact = 0;
  double dissipated = 0;     ///< energy dissipated in this step (dashpots + slip)
};

/// One contact, for coarse-grained stresses: the force on grain i and the branch to its partner.
struct ContactRecord {
  std::uint32_t i = 0;
  std::int32_t j = 0; ///< grain index, or -1 - WallId for a wall contact
  Vec3 xi;            ///< centre of i
  Vec3 xj;            ///< centre of j's image, or the contact point on a wall
  Vec3 force;         ///< force on i
};

/// Everything that determines the future of a run: saving and loading it restarts a run bit
/// for bit (the Verlet list and its history included, so rebuild times do not move).
struct EngineState {
  std::uint64_t step = 0;
  double time = 0;
  Particles particles;
  NeighbourList list;
  WallList walls; ///< the walls' lists and springs (wall_list.hpp)
};

class ForceLoop;
struct ThreadWork;
struct HalfKick;

/// What the drift gathers besides moving the grains: each grain's displacement since the list's
/// rebuild, as the streamwise range [lo, hi] and the largest transverse square, and the same
/// since the near list was made. They settle most steps' rebuild and near-list checks without
/// their own passes; min and max are exact in any order, so any split among threads gives the
/// same bounds.
///
/// The streamwise range is also kept per cell of the cross-section (drift_cell,
/// neighbour_list.hpp), for the cell-by-cell criterion of a sheared flow.
struct DriftBounds {
  double lo = std::numeric_limits<double>::infinity(), hi = -lo, yz2 = 0.0;
  double near_lo = lo, near_hi = hi, near_yz2 = 0.0;
  std::array<double, kDriftCells> slab_lo, slab_hi;
  DriftBounds() noexcept {
    slab_lo.fill(std::numeric_limits<double>::infinity());
    slab_hi.fill(-std::numeric_limits<double>::infinity());
  }
  void merge(const DriftBounds& o) noexcept {
    lo = std::min(lo, o.lo), hi = std::max(hi, o.hi), yz2 = std::max(yz2, o.yz2);
    near_lo = std::min(near_lo, o.near_lo), near_hi = std::max(near_hi, o.near_hi);
    near_yz2 = std::max(near_yz2, o.near_yz2);
    for (int s = 0; s < kDriftCells; ++s)
      slab_lo[s] = std::min(slab_lo[s], o.slab_lo[s]),
      slab_hi[s] = std::max(slab_hi[s], o.slab_hi[s]);
  }
};

/// The cell-by-cell test of NeighbourList::needs_rebuild() from the drift's bounds.
inline bool cells_surely_within(const DriftBounds& b, const NeighbourList& nl) noexcept {
  return cells_within(b.slab_lo.data(), b.slab_hi.data(), b.yz2, 0.5 * nl.skin, 1.0 - 1e-9,
                      nl.drift_columns);
}

class Simulation {
public:
  Simulation(Scene scene, DerivedContacts contacts, Particles initial);
  ~Simulation();
  Simulation(const Simulation&) = delete;
  Simulation& operator=(const Simulation&) = delete;

  /// Advances one step. With `tally`, the forces of this step are also measured; with
  /// `records`, every contact is listed (for stresses).
  /// With `leave_open`, the step ends with the next one's first half kick and drift, done in
  /// its own last pass over the grains (one sweep of memory fewer): the caller promises to
  /// call step() next and to look at nothing before that (the grains are half a step ahead
  /// then; open() says so). The same bits as without.
  void step(StepTally* tally = nullptr, std::vector<ContactRecord>* records = nullptr,
            bool leave_open = false);
  /// `steps` steps, each but the last leaving the next open.
  void run(std::uint64_t steps);

  double time() const noexcept { return state_.time; }
  /// The time after `step` steps (what time() reads then).
  double time_at(std::uint64_t step) const noexcept {
    return static_cast<double>(step) * contacts_.dt;
  }
  double dt() const noexcept { return contacts_.dt; }
  std::uint64_t step_count() const noexcept { return state_.step; }
  /// The last step left the next one open (step(..., leave_open)): the grains are half a step
  /// ahead of step_count() until the next step().
  bool open() const noexcept { return opened_; }
  const Particles& particles() const noexcept { return state_.particles; }
  /// Positions and velocities may be changed; radii and masses not (the force loop was chosen
  /// for them: load_state() with new grains instead).
  Particles& particles_mut() noexcept { return state_.particles; }
  const Scene& scene() const noexcept { return scene_; }
  const DerivedContacts& contacts() const noexcept { return contacts_; }
  const NeighbourList& neighbour_list() const noexcept { return state_.list; }
  const WallList& walls() const noexcept { return state_.walls; }
  Vec3 gravity() const noexcept { return gravity_; }
  Periodicity box() const noexcept { return box_; }
  /// Name of the compiled force-loop variant (recorded in output files).
  std::string force_loop_name() const;
  bool rotation_enabled() const noexcept { return rotation_; }

  /// Kinetic energies (translational, rotational) and gravitational potential -m g.x.
  double kinetic_translational() const noexcept;
  double kinetic_rotational() const noexcept;
  double potential_gravity() const noexcept;
  /// Mean streamwise velocity V_L = sum m v_x / sum m.
  double mean_velocity_x() const noexcept;

  /// Throws std::logic_error while the next step is open (open()): that state is no step's.
  EngineState save_state() const;
  /// The state itself, for writing it out without a copy (a checkpoint of 1e6 grains would
  /// otherwise hold the run's memory twice).
  const EngineState& state() const noexcept { return state_; }
  void load_state(EngineState s);
  /// Rebuild the list every `n` steps instead of by the skin criterion (tests); 0 = skin.
  void set_forced_rebuild_interval(std::uint64_t n) noexcept { forced_rebuild_ = n; }
  int threads() const noexcept { return threads_; }
  /// How often the force loop made its near list (contact.near_skin; 0 when it has none).
  std::uint64_t near_list_builds() const noexcept;

private:
  /// `transverse_drift`: the largest y-z displacement since the list was built (ForceLoopContext).
  /// `refresh_near`: scan the whole Verlet list and make the near list anew (ThreadWork).
  void compute_forces(StepTally* tally, std::vector<ContactRecord>* records,
                      double transverse_drift, const HalfKick* kick = nullptr,
                      bool refresh_near = true, bool open_next = false);
  void rebuild_list(); // renumbers the grains first when their order has decayed
  void prepare_threads();
  void select_force_loop(); // for the scene's effects and the grains' sizes
  Scene scene_;
  DerivedContacts contacts_;
  EngineState state_;
  Periodicity box_;
  Vec3 gravity_;
  std::unique_ptr<ForceLoop> loop_;
  bool rotation_ = true;
  std::uint64_t forced_rebuild_ = 0;
  int threads_ = 1;
  std::unique_ptr<ThreadWork> work_;       // how the grains are shared among threads
  std::uint64_t work_for_rebuild_ = ~0ull; // the list rebuild work_ was cut for
  bool opened_ = false;                    // the last step left the next open
  DriftBounds opened_bounds_;              // the bounds of that drift
};

/// Random, non-overlapping initial packing of N = 6 H L W / pi grains, reproducible from the seed.
Particles make_initial_packing(const Scene& scene);
/// The scene's initial grains: initial.lammps_data when given (checked against the channel),
/// else make_initial_packing.
Particles initial_particles(const Scene& scene);

} // namespace chute::dem
