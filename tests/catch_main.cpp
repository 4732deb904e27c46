#define CATCH_CONFIG_RUNNER
#include <catch2/catch.hpp>
#include <gsl/gsl_errno.h>

int main(int argc, char* argv[]) {
  gsl_set_error_handler_off(); // as in chute's main: GSL statuses are checked, never aborted on
  return Catch::Session().run(argc, argv);
}
