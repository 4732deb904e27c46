// chute: one executable, one subcommand per job. Parsing and exit codes live here; the work is in
// the libraries. Exit codes: 0 success, 2 bad usage or bad input, 1 a failed run.
#include <CLI/CLI.hpp>
#include <gsl/gsl_errno.h>
#include <iostream>

#include "chute/cli/registry.hpp"
#include "chute/common/error.hpp"
#include "chute/common/malloc_policy.hpp"
#include "chute/common/provenance.hpp"
#include "chute/common/version.hpp"

int main(int argc, char** argv) {
  // GSL's default handler aborts the process; every GSL status is checked where it is returned.
  gsl_set_error_handler_off();
  chute::fix_mmap_threshold();
  for (int i = 0; i < argc; ++i) chute::command_line() += (i ? " " : "") + std::string(argv[i]);

  CLI::App app{"chute: DEM, calibration and a reduced model of confined granular chute flows"};
  app.set_version_flag("--version", std::string(chute::kVersion) + " (" + chute::kGitVersion + ")");
  app.require_subcommand(1);
  for (const auto& add : chute::cli::registry()) add(app);
  chute::cli::add_demo_commands(app); // the README's first command: the whole pipeline
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : 2;
  } catch (const chute::InputError& e) {
    std::cerr << "chute: error: " << e.what() << "\n";
    return 2;
  } catch (const chute::RunError& e) {
    std::cerr << "chute: run failed: " << e.what() << "\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "chute: run failed: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
