#pragma once
// The production run: progress, output, checkpoints, steady state (`chute dem run`).
#include <CLI/CLI.hpp>
#include <string>
#include <vector>

namespace chute::dem {

struct RunOptions {
  std::string scene_path;
  std::string output;
  std::vector<std::string> overrides;
  int threads = 0;
  std::string resume;
  bool quiet = false;
};

/// Runs `chute dem run`; throws InputError (exit 2) or RunError (exit 1).
void run_command(const RunOptions& options);

/// Further `chute dem` subcommands of the run driver (e.g. `info`).
void add_more_dem_commands(CLI::App& dem);

} // namespace chute::dem
