#include "../../dem/apps/cli_registry.hpp"
namespace chute::cli {
void add_calibrate_commands(CLI::App& app) { (void)app; } // filled in by the calibration part
} // namespace chute::cli
