// Minimal run driver (HDF5 output, checkpoints and steady state come with the production-run
// work): runs the scene for run.duration and prints a summary.
#include "chute/dem/run_driver.hpp"

#include <chrono>
#include <cmath>
#include <iomanip>
#include <iostream>

#include "chute/common/error.hpp"
#include "chute/dem/simulation.hpp"
#include "chute/dem/units.hpp"

namespace chute::dem {

void run_command(const RunOptions& o) {
  std::vector<std::string> sets = o.overrides;
  if (o.threads > 0) sets.push_back("run.threads=" + std::to_string(o.threads));
  Scene s = o.scene_path.empty() ? default_scene(sets) : load_scene_file(o.scene_path, sets);
  DerivedContacts d = derive_contacts(s);
  Simulation sim(s, d, make_initial_packing(s));
  const auto steps = static_cast<std::uint64_t>(std::llround(s.duration / d.dt));
  const auto t0 = std::chrono::steady_clock::now();
  std::cout << "chute dem run: " << s.origin << ", N = " << sim.particles().size()
            << ", theta = " << s.angle_deg() << " deg, dt = " << d.dt << ", " << steps
            << " steps, force loop " << sim.force_loop_name() << "\n";
  for (std::uint64_t k = 0; k < steps; ++k) sim.step();
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::cout << std::setprecision(6) << "t = " << sim.time() << ", V_L = " << sim.mean_velocity_x()
            << ", E_k = " << sim.kinetic_translational() << ", wall time " << wall << " s ("
            << sim.particles().size() * steps / std::max(wall, 1e-9) << " particle-steps/s)\n";
}

void add_more_dem_commands(CLI::App&) {}

} // namespace chute::dem
