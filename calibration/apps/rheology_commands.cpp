// `chute calibrate rheology RUNS... -o FILE`: the local mu(I) and phi(I) from the runs'
// cross-section fields (chute/calibration/rheology.hpp). Exit 0 written, 1 (RunError) a fit
// that is not usable or that the transverse model would refuse (after the report), 2
// (InputError) bad input, or no usable run.
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "chute/calibration/rheology_report.hpp"
#include "chute/common/error.hpp"

namespace chute::cli {
namespace {

using namespace chute::calibration;

struct RheologyArgs {
  std::vector<std::string> inputs;
  std::string output;
  double phi_min = 0.3;
  std::vector<double> i_range{1e-3, 1.0};
  bool include_unsteady = false;
  bool json = false;
  std::string method = "lm_accel";
};

void run_rheology(const RheologyArgs& a) {
  RheologyOptions o;
  o.phi_min = a.phi_min;
  if (a.i_range.size() != 2)
    throw InputError("--i-range takes two numbers LO,HI; got " + std::to_string(a.i_range.size()));
  o.i_min = a.i_range[0];
  o.i_max = a.i_range[1];
  o.fit.method = a.method == "lm" ? Method::lm : Method::lm_accel;
  RheologyInputs in = read_rheology_inputs(a.inputs, a.include_unsteady);
  RheologyResult r = fit_rheology(in.fields, o);
  r.skipped = in.skipped;
  r.unsteady_included = in.unsteady_included;

  if (a.json) {
    Json j;
    j.begin_object();
    rheology_to_json(j, r, o);
    j.string("output", a.output).boolean("written", r.writable());
    j.end_object();
    std::cout << j.str() << "\n";
  } else {
    print_rheology(std::cout, r, o);
  }
  if (!r.writable()) {
    std::cerr << "chute: " << a.output << " not written\n";
    std::string why;
    for (const auto& p : r.problems) why += (why.empty() ? "" : "; ") + p;
    throw RunError("mu(I) is not usable: " + why);
  }
  write_rheology_file(a.output, r, Provenance::current(a.inputs));
  if (!a.json) std::cout << "wrote " << a.output << "\n";
}

} // namespace

// Called by add_calibrate_commands (calibrate_commands.cpp) on the `calibrate` subcommand.
void add_calibrate_rheology(CLI::App& calibrate) {
  auto a = std::make_shared<RheologyArgs>();
  auto* cmd = calibrate.add_subcommand(
      "rheology", "Measure mu(I) and phi(I) from the runs' cross-section fields (stress and "
                  "velocity) and write a calibration file with [rheology]");
  cmd->add_option("RUNS", a->inputs, "run files (.h5) with the stress fields in /fields")
      ->required();
  cmd->add_option("-o,--output", a->output, "calibration file to write (TOML)")->required();
  cmd->add_option("--phi-min", a->phi_min, "dense cells: phi >= this")->capture_default_str();
  cmd->add_option("--i-range", a->i_range, "fit the cells with I in LO,HI")
      ->delimiter(',')
      ->expected(2)
      ->capture_default_str();
  cmd->add_flag("--include-unsteady", a->include_unsteady,
                "also use finished runs that never became steady (their averaged fields)");
  cmd->add_flag("--json", a->json, "print the report as JSON on stdout");
  cmd->add_option("--method", a->method,
                  "trust-region method: lm or lm_accel (geodesic acceleration)")
      ->check(CLI::IsMember({"lm", "lm_accel"}))
      ->capture_default_str();
  cmd->callback([a] { run_rheology(*a); });
}

} // namespace chute::cli
