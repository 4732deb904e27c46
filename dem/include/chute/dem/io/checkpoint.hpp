#pragma once
// The engine's full state (Simulation::save_state) in an HDF5 group, bit for bit: every
// per-grain array (forces and torques of the last step included, since velocity Verlet's first
// half kick uses them), image counters, the Verlet list with its entries, tangential history,
// positions at the last rebuild and rebuild count, and the wall history. Loading it into a
// Simulation of the same scene continues the trajectory exactly (serial runs).
#include <hdf5.h>

#include "chute/dem/simulation.hpp"

namespace chute::dem::io {

/// Writes `s` into the (empty) group `g`.
void save_engine_state(hid_t g, const EngineState& s);
/// Reads a state written by save_engine_state; throws InputError naming what is missing or
/// inconsistent (a damaged checkpoint is refused, never half-loaded).
EngineState load_engine_state(hid_t g);

} // namespace chute::dem::io
