#include "cli_registry.hpp"
namespace chute::cli {
void add_dem_commands(CLI::App& app) { (void)app; }
} // namespace chute::cli
