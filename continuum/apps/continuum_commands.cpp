#include "../../dem/apps/cli_registry.hpp"
namespace chute::cli {
void add_continuum_commands(CLI::App& app) { (void)app; } // filled in by the continuum part
} // namespace chute::cli
