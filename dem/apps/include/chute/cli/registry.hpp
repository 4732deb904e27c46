#pragma once
// Each part adds its subcommands here: one line per part. Callbacks throw chute::InputError
// (exit 2) or chute::RunError (exit 1).
#include <CLI/CLI.hpp>
#include <functional>
#include <vector>

namespace chute::cli {
void add_dem_commands(CLI::App& app);       // dem/apps/dem_commands.cpp
void add_calibrate_commands(CLI::App& app); // calibration/apps/calibrate_commands.cpp
void add_continuum_commands(CLI::App& app); // continuum/apps/continuum_commands.cpp
void add_validate_commands(CLI::App& app);  // continuum/apps/validate_commands.cpp
void add_sweep_commands(CLI::App& app);     // dem/apps/sweep_commands.cpp
void add_demo_commands(CLI::App& app);      // continuum/apps/demo_commands.cpp (by chute.cpp)

inline std::vector<std::function<void(CLI::App&)>> registry() {
  return {add_dem_commands, add_calibrate_commands, add_continuum_commands, add_validate_commands,
          add_sweep_commands};
}
} // namespace chute::cli
