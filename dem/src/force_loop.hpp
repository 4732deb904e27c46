#pragma once
// The force loop, compiled once per combination of effects. A variant without tangential
// history stores none and computes no torques; a variant without side walls has no wall code;
// a variant for a bed of one grain size loads no radii or masses. Selection happens once at
// setup (force_loop_registry.cpp); nothing checks flags per contact.
//
// This header is the interface the step uses (ForceLoop, ForceLoopContext); the pieces:
//   force_loop_passes.hpp  ForceLoopImpl, the variants' passes over each block of grains
//   force_loop_lanes.hpp   ContactBatch, the lane buffers the passes fill and read
//   force_loop_work.hpp    ThreadWork, the blocks and the threads' ranges
//   near_list.hpp          NearList, the Verlet entries near touching
//   wall_screen.hpp        WallScreen, the grains of each block the wall pass tests
//   verlet.hpp             HalfKick and Drift, shared with Simulation::step
#include <limits>
#include <memory>
#include <optional>
#include <vector>

#include "chute/dem/contact/coefficients.hpp"
#include "chute/dem/scene.hpp"
#include "chute/dem/simulation.hpp"
#include "force_loop_work.hpp"
#include "verlet.hpp"

namespace chute::dem {

struct ForceLoopContext {
  EngineState& state;
  const Periodicity& box;
  const Vec3& gravity;
  double dt;
  ThreadWork& work; // prepared for the current list
  /// The largest displacement of a grain across the channel (in y and z) since the list was
  /// built; the walls' lists made for the rebuild positions (ThreadWork::wall_at) hold up to
  /// skin/2. Beyond that, or unknown (infinity), they are made for the present positions.
  double transverse_drift = std::numeric_limits<double>::infinity();
  const HalfKick* kick = nullptr; ///< the step's second half kick, or none (forces only)
  /// Scan every list entry and make the near list anew (ThreadWork::near); else the near list
  /// is scanned, when it is valid.
  bool refresh_near = true;
  /// Also open the next step: after the second half kick, each grain gets the next step's
  /// first half kick and drift in the same pass (the caller asks for it when nothing looks at
  /// the grains in between: one sweep of memory fewer per step, the same bits), and each
  /// range's bounds go to ThreadWork::opened.
  bool open_next = false;
};

class ForceLoop {
public:
  virtual ~ForceLoop() = default;
  virtual void compute(ForceLoopContext& ctx, StepTally* tally,
                       std::vector<ContactRecord>* records) = 0;
  virtual const char* name() const noexcept = 0;
  virtual bool has_history() const noexcept = 0;
  virtual bool has_torque() const noexcept = 0;
  /// The grain this variant was compiled for a bed of (its kicks use its 1/m and 1/I), or null
  /// for the variant that reads sizes per grain.
  virtual const UniformGrain* grain() const noexcept = 0;
};

/// Picks the compiled variant for the scene (the one place that lists them).
/// `grain`: the radius and mass all grains share (uniform_grain()), or none.
std::unique_ptr<ForceLoop> make_force_loop(const Scene& scene, const DerivedContacts& c,
                                           const std::optional<UniformGrain>& grain);

} // namespace chute::dem
