// Reports of `chute calibrate rheology` (chute/calibration/rheology_report.hpp).
#include "chute/calibration/rheology_report.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <iomanip>
#include <sstream>

#include "chute/common/error.hpp"

namespace chute::calibration {
namespace {

std::string g(double v, int prec = 5) {
  if (std::isinf(v)) return "inf";
  if (std::isnan(v)) return "-";
  std::ostringstream os;
  os << std::setprecision(prec) << v;
  return os.str();
}

/// TOML float with 17 significant digits (exact round trip), always looking like a float.
std::string tn(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  std::string s = buf;
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
  return s;
}

PaperValues defaults() {
  return {{"mu_s", jop2006::mu_s}, {"mu_2", jop2006::mu_2}, {"i0", jop2006::i0}};
}

std::string selection_text(const RheologyOptions& o) {
  std::ostringstream os;
  os << "phi >= " << g(o.phi_min) << ", p > 0, shear rate > 0, >= " << o.margin_cells
     << " cells from the side walls and the base, I in [" << g(o.i_min) << ", " << g(o.i_max)
     << "]";
  return os.str();
}

std::string region_label(const RegionStats& s, const RheologyOptions& o) {
  switch (s.region) {
  case Region::base:
    return "base (z < " + g(o.base_layer) + ")";
  case Region::walls:
    return "walls (y < " + g(o.wall_layer) + " or y > W - " + g(o.wall_layer) + ")";
  case Region::core:
    return "core";
  case Region::dilute:
    return "dilute (phi < " + g(o.phi_min) + ")";
  }
  return "?";
}

void print_params(std::ostream& os, const FitResult& r, const PaperValues& ref,
                  const char* ref_name) {
  os << "  " << std::left << std::setw(12) << "parameter" << std::setw(14) << "fit" << std::setw(14)
     << "stderr" << ref_name << "\n";
  for (const auto& p : r.params) {
    const auto it = ref.find(p.name);
    os << "  " << std::setw(12) << p.name << std::setw(14) << g(p.value) << std::setw(14)
       << g(p.stderr_, 3) << (it == ref.end() ? "-" : g(it->second)) << "\n";
  }
  os << std::right;
  os << "  RMS residual " << g(std::sqrt(r.chi2_dof), 3) << " (unit weights), condition number "
     << g(r.condition_number, 3) << ", " << r.method << ", " << r.iterations << " iterations; "
     << r.reason << "\n";
  os << "  status: " << status_word(r) << "\n";
  for (const auto& p : r.problems) os << "  problem: " << p << "\n";
  for (const auto& w : r.warnings) os << "  warning: " << w << "\n";
}

} // namespace

void print_rheology(std::ostream& os, const RheologyResult& r, const RheologyOptions& o) {
  const SelectionCounts& n = r.counts;
  os << "local rheology from " << r.runs.size() << " run" << (r.runs.size() == 1 ? "" : "s") << ": "
     << n.with_grains << " cells with grains, " << n.selected << " selected\n";
  os << "  selection: " << selection_text(o) << "\n";
  os << "  left out: " << n.dilute << " dilute, " << n.no_pressure << " without pressure, "
     << n.no_shear << " without shear, " << n.margin << " at the walls or the base, "
     << n.outside_range << " with I outside the range\n";
  os << "mu(I) = mu_s + (mu_2 - mu_s) / (1 + I0/I): " << r.mu_fit.n_points << " cells, "
     << r.mu_fit.dof << " dof\n";
  print_params(os, r.mu_fit, defaults(), "transverse model default (Jop et al. 2006)");
  os << "phi(I) = phi_max - b I: " << r.phi_fit.n_points << " cells\n";
  print_params(os, r.phi_fit, {}, "");
  os << "where the fitted mu(I) holds (all valid cells of each region):\n";
  os << "  " << std::left << std::setw(30) << "region" << std::right << std::setw(8) << "cells"
     << std::setw(8) << "fitted" << std::setw(14) << "RMS mu rel." << std::setw(18)
     << "misalign. [deg]" << std::setw(12) << "median I"
     << "\n";
  for (const auto& s : r.regions) {
    os << "  " << std::left << std::setw(30) << region_label(s, o) << std::right << std::setw(8)
       << s.cells;
    if (s.region == Region::dilute) {
      os << std::setw(8) << "-"
         << "  (excluded, counted)\n";
      continue;
    }
    os << std::setw(8) << s.selected << std::setw(14) << g(s.rms_relative, 3) << std::setw(18)
       << g(s.median_misalignment_deg, 3) << std::setw(12) << g(s.median_inertial, 3) << "\n";
  }
  for (const auto& p : r.unsteady_included) os << "note: " << p << " is not steady; used\n";
  print_skipped(os, r.skipped);
  for (const auto& p : r.problems) os << "not writable: " << p << "\n";
}

void rheology_to_json(Json& j, const RheologyResult& r, const RheologyOptions& o) {
  FitResult mu = r.mu_fit, phi = r.phi_fit; // per-cell residuals would be most of the report
  mu.residuals.clear(), mu.normalized_residuals.clear();
  phi.residuals.clear(), phi.normalized_residuals.clear();
  j.begin_object("mu_fit");
  fit_to_json(j, mu, defaults());
  j.end_object();
  j.begin_object("phi_fit");
  fit_to_json(j, phi, {});
  j.end_object();
  j.begin_object("defaults")
      .number("mu_s", jop2006::mu_s)
      .number("mu_2", jop2006::mu_2)
      .number("i0", jop2006::i0)
      .string("source", "Jop, Forterre & Pouliquen 2006 (the transverse model's default)")
      .end_object();
  const SelectionCounts& n = r.counts;
  j.begin_object("selection")
      .number("phi_min", o.phi_min)
      .number("i_min", o.i_min)
      .number("i_max", o.i_max)
      .integer("margin_cells", (long long)o.margin_cells)
      .integer("with_grains", (long long)n.with_grains)
      .integer("dilute", (long long)n.dilute)
      .integer("no_pressure", (long long)n.no_pressure)
      .integer("no_shear", (long long)n.no_shear)
      .integer("margin", (long long)n.margin)
      .integer("outside_range", (long long)n.outside_range)
      .integer("selected", (long long)n.selected)
      .end_object();
  j.begin_array("regions");
  for (const auto& s : r.regions)
    j.begin_object()
        .string("region", to_string(s.region))
        .integer("cells", (long long)s.cells)
        .integer("selected", (long long)s.selected)
        .number("rms_relative", s.rms_relative)
        .number("median_misalignment_deg", s.median_misalignment_deg)
        .number("median_inertial", s.median_inertial)
        .end_object();
  j.end_array();
  j.strings("runs", r.runs).strings("unsteady_included", r.unsteady_included);
  j.begin_array("skipped");
  for (const auto& s : r.skipped)
    j.begin_object().string("source", s.source).string("reason", s.reason).end_object();
  j.end_array();
  j.strings("problems", r.problems).boolean("writable", r.writable());
}

std::string rheology_toml(const RheologyResult& r, const Provenance& prov) {
  if (!r.writable()) throw InputError("internal: [rheology] written from an unusable fit");
  const FitResult& f = r.mu_fit;
  std::ostringstream os;
  os << "# chute calibration file: the local rheology mu(I) measured from the DEM's\n"
        "# cross-section fields (chute calibrate rheology). Units D = m = g = 1. Tables absent\n"
        "# below fall back to the reader's documented default.\n";
  os << "format = \"chute-calibration\"\nformat_version = 1\n";
  os << "code_version = " << Json::quote(prov.code_version) << "\n";
  os << "created = " << Json::quote(prov.created) << "\n";
  os << "command = " << Json::quote(prov.command) << "\n";
  os << "runs = [";
  for (std::size_t i = 0; i < prov.runs.size(); ++i)
    os << (i ? ", " : "") << Json::quote(prov.runs[i]);
  os << "]\n";
  os << "\n[rheology]  # mu(I) = mu_s + (mu_2 - mu_s) / (1 + I0/I), read by the transverse model\n";
  os << "# " << f.model << ": " << status_word(f) << ", " << f.method << ", " << f.reason << ", "
     << f.n_points << " cells of " << r.runs.size() << " run(s)\n";
  for (const auto& w : f.warnings) os << "# warning: " << w << "\n";
  os << "# stderr: mu_s " << g(f.stderr_of("mu_s"), 3) << ", mu_2 " << g(f.stderr_of("mu_2"), 3)
     << ", i0 " << g(f.stderr_of("i0"), 3) << "; RMS residual " << g(std::sqrt(f.chi2_dof), 3)
     << "\n";
  os << "# phi(I) = phi_max - b I (not read by the models): phi_max = "
     << g(r.phi_fit.value("phi_max")) << ", b = " << g(r.phi_fit.value("b")) << "\n";
  for (const auto& s : r.regions)
    os << "# region " << to_string(s.region) << ": " << s.cells << " cells"
       << (s.region == Region::dilute
               ? std::string(" (excluded)")
               : ", RMS relative residual " + g(s.rms_relative, 3) + ", median misalignment " +
                     g(s.median_misalignment_deg, 3) + " deg")
       << "\n";
  os << "mu_s = " << tn(f.value("mu_s")) << "\n";
  os << "mu_2 = " << tn(f.value("mu_2")) << "\n";
  os << "i0 = " << tn(f.value("i0")) << "\n";
  return os.str();
}

void write_rheology_file(const std::string& path, const RheologyResult& r, const Provenance& prov) {
  write_calibration_text(path, rheology_toml(r, prov));
}

} // namespace chute::calibration
