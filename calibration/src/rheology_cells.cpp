// The local rheology over runs (chute/calibration/rheology.hpp): which runs have the fields,
// which cells are dense and away from the boundaries, the fits over all of them, and how well
// the fitted law holds in each region of the cross-section.
#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "chute/calibration/fits.hpp"
#include "chute/calibration/rheology.hpp"
#include "chute/common/error.hpp"
#include "chute/dem/io/h5.hpp"

namespace chute::calibration {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string fmt(double v, int prec = 3) {
  std::ostringstream os;
  os.precision(prec);
  os << v;
  return os.str();
}

double median(std::vector<double> v) {
  v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return !std::isfinite(x); }), v.end());
  if (v.empty()) return kNaN;
  const std::size_t h = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + h, v.end());
  const double upper = v[h];
  if (v.size() % 2) return upper;
  return 0.5 * (upper + *std::max_element(v.begin(), v.begin() + h));
}

std::string join(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : ", ") + x;
  return s;
}

/// Why a run with /fields cannot be used, or "" when it can.
std::string missing_maps(const runfile::FieldsInventory& inv) {
  if (!inv.present) return "no /fields (its run had no fields diagnostics)";
  std::vector<std::string> missing;
  for (const auto& m : rheology_required_maps())
    if (!inv.has(m)) missing.push_back(m);
  if (missing.empty()) return "";
  const bool stress = std::any_of(missing.begin(), missing.end(),
                                  [](const std::string& m) { return m.rfind("stress_", 0) == 0; });
  std::string why = "no " + join(missing) + " in /fields";
  if (stress && inv.dropped.find("stress_") != std::string::npos)
    why += " (dropped by chute dem export: export with --all-fields, or use the run file)";
  else if (stress)
    why += " (the stress needs the 'fields' diagnostics in output.diagnostics)";
  return why;
}

} // namespace

std::string to_string(Region r) {
  switch (r) {
  case Region::base:
    return "base";
  case Region::walls:
    return "walls";
  case Region::core:
    return "core";
  case Region::dilute:
    return "dilute";
  }
  return "?";
}

std::vector<RheologyCell> rheology_cells(const runfile::CrossSectionFields& f,
                                         const RheologyOptions& o, std::size_t run,
                                         SelectionCounts& n) {
  const std::vector<Sym3> d = strain_rate_field(f), s = stress_field(f);
  const std::vector<double>& phi = f.map("phi");
  const std::size_t m = o.margin_cells;
  std::vector<RheologyCell> out;
  for (std::size_t k = 0; k < f.n_z; ++k)
    for (std::size_t j = 0; j < f.n_y; ++j) {
      const std::size_t c = k * f.n_y + j;
      if (!(phi[c] > 0.0)) continue; // no grain seen (0, or NaN in a damaged map)
      ++n.with_grains;
      RheologyCell cell;
      cell.run = run;
      cell.y = f.y[j];
      cell.z = f.z[k];
      cell.phi = phi[c];
      cell.inv = cell_invariants(s[c], d[c], o.grain_diameter, o.rho_s);
      const bool near_wall =
          !f.periodic_y && (cell.y < o.wall_layer || cell.y > f.width - o.wall_layer);
      cell.region = phi[c] < o.phi_min      ? Region::dilute
                    : cell.z < o.base_layer ? Region::base
                    : near_wall             ? Region::walls
                                            : Region::core;
      const CellInvariants& v = cell.inv;
      const bool pressed = v.p > 0.0 && std::isfinite(v.p) && std::isfinite(v.tau);
      const bool sheared = v.shear_rate > 0.0 && std::isfinite(v.shear_rate);
      const bool in_margin = k < m || (!f.periodic_y && (j < m || j + m >= f.n_y));
      const bool in_range = v.inertial >= o.i_min && v.inertial <= o.i_max;
      cell.valid = cell.region != Region::dilute && pressed && sheared && std::isfinite(v.mu) &&
                   std::isfinite(v.inertial);
      cell.selected = cell.valid && !in_margin && in_range;
      if (cell.region == Region::dilute)
        ++n.dilute;
      else if (!pressed)
        ++n.no_pressure;
      else if (!sheared)
        ++n.no_shear;
      else if (in_margin)
        ++n.margin;
      else if (!in_range)
        ++n.outside_range;
      else
        ++n.selected;
      out.push_back(cell);
    }
  return out;
}

RheologyInputs read_rheology_inputs(const std::vector<std::string>& paths, bool include_unsteady) {
  // Run files only (a CSV table has no fields); then the summaries decide steadiness and
  // refuse a file given twice, as for the other fits.
  for (const auto& p : paths) {
    dem::h5::Quiet quiet;
    if (H5Fis_hdf5(p.c_str()) <= 0)
      throw InputError("'" + p +
                       "' is not a run file (not readable HDF5: missing, a CSV table, "
                       "truncated or damaged); calibrate rheology reads run files with /fields");
  }
  InputSet in = read_inputs(paths, include_unsteady);
  RheologyInputs out;
  out.skipped = in.skipped;
  out.unsteady_included = in.unsteady_included;
  for (const auto& run : in.runs) {
    const std::string why = missing_maps(runfile::inspect_fields(run.path));
    if (!why.empty()) {
      out.skipped.push_back({run.path, why});
      continue;
    }
    out.fields.push_back(
        runfile::read_fields(run.path, rheology_required_maps(), rheology_optional_maps()));
  }
  if (out.fields.empty()) {
    std::string why;
    for (const auto& s : out.skipped) why += "\n  " + s.source + ": " + s.reason;
    throw InputError("no usable run: calibrate rheology needs steady runs with the stress "
                     "fields (stress_xx ... stress_yz in /fields)" +
                     why);
  }
  return out;
}

RheologyResult fit_rheology(const std::vector<runfile::CrossSectionFields>& runs,
                            const RheologyOptions& o) {
  if (!(o.phi_min > 0.0 && o.phi_min < 1.0))
    throw InputError(out_of_range_message("--phi-min", fmt(o.phi_min), "(0, 1)"));
  if (!(o.i_min > 0.0 && o.i_max > o.i_min && std::isfinite(o.i_max)))
    throw InputError(out_of_range_message("--i-range", fmt(o.i_min) + "," + fmt(o.i_max),
                                          "0 < lo < hi, finite"));
  RheologyResult r;
  std::vector<RheologyCell> cells;
  for (std::size_t q = 0; q < runs.size(); ++q) {
    const auto c = rheology_cells(runs[q], o, q, r.counts);
    cells.insert(cells.end(), c.begin(), c.end());
    r.runs.push_back(runs[q].path);
  }
  std::vector<double> in, mu, phi;
  for (const auto& c : cells)
    if (c.selected) in.push_back(c.inv.inertial), mu.push_back(c.inv.mu), phi.push_back(c.phi);
  if (in.size() < 4)
    throw InputError("calibrate rheology: " + std::to_string(in.size()) + " of " +
                     std::to_string(r.counts.with_grains) + " cells with grains selected (" +
                     std::to_string(r.counts.dilute) + " dilute, " +
                     std::to_string(r.counts.no_pressure) + " without pressure, " +
                     std::to_string(r.counts.no_shear) + " without shear, " +
                     std::to_string(r.counts.margin) + " next to a wall or the base, " +
                     std::to_string(r.counts.outside_range) + " with I outside [" + fmt(o.i_min) +
                     ", " + fmt(o.i_max) + "]); the fit needs at least 4");
  r.mu_fit = fit_mu_of_i(in, mu, o.fit);
  r.mu_fit.warnings.push_back(
      "unit weights over " + std::to_string(in.size()) +
      " cells: neighbouring cells share the "
      "coarse-graining kernel, so the standard errors (from the scatter) are lower bounds");

  // A kernel much narrower than a grain maps the grain layers (phi, stress peaked on them),
  // not a continuum: the local mu and phi then scatter from cell to cell.
  for (const auto& f : runs)
    if (f.kernel == "bins" || (f.cg_width >= 0.0 && f.cg_width < 0.25))
      r.mu_fit.warnings.push_back(
          f.path + ": coarse-graining " +
          (f.kernel == "bins" ? std::string("by bins") : "width " + fmt(f.cg_width) + " D") +
          " resolves the grain layers, not a continuum; run with output.cg_width near 0.5");

  // phi(I) = phi_max - b I: the line phi = slope I + intercept, renamed.
  r.phi_fit = fit_line(in, phi, std::vector<double>(in.size(), 1.0), "phi(I)", o.fit);
  for (auto& p : r.phi_fit.params) {
    if (p.name == "slope")
      p.name = "b", p.value = -p.value;
    else if (p.name == "intercept")
      p.name = "phi_max";
  }
  // Order phi_max, b: the covariance [ss, si, is, ii] becomes [ii, -is, -si, ss].
  std::swap(r.phi_fit.params[0], r.phi_fit.params[1]);
  auto& c = r.phi_fit.covariance;
  c = {c[3], -c[2], -c[1], c[0]};

  if (!r.mu_fit.ok())
    for (const auto& p : r.mu_fit.problems) r.problems.push_back("mu(I): " + p);
  if (!r.mu_fit.ok() && r.mu_fit.problems.empty())
    r.problems.push_back("mu(I) is not usable: " + r.mu_fit.reason);
  // The ranges continuum/src/calibration.cpp accepts in [rheology].
  const double ms = r.mu_fit.value("mu_s"), m2 = r.mu_fit.value("mu_2"), i0 = r.mu_fit.value("i0");
  if (!(ms >= 0.0 && ms <= 10.0))
    r.problems.push_back(out_of_range_message("mu_s", fmt(ms), "[0, 10] (the transverse model)"));
  if (!(m2 >= ms && m2 <= 10.0))
    r.problems.push_back(
        out_of_range_message("mu_2", fmt(m2), "[mu_s, 10] (the transverse model)"));
  if (!(i0 > 1e-9 && i0 <= 1e9))
    r.problems.push_back(out_of_range_message("i0", fmt(i0), "(0, 1e9] (the transverse model)"));

  // Where the law holds: every valid cell of a region, fitted or not.
  const bool walls =
      std::any_of(runs.begin(), runs.end(), [](const auto& f) { return !f.periodic_y; });
  for (Region g : {Region::base, Region::walls, Region::core, Region::dilute}) {
    if (g == Region::walls && !walls) continue;
    RegionStats st;
    st.region = g;
    std::vector<double> angle, inertial;
    double ss = 0.0;
    for (const auto& c : cells) {
      if (c.region != g) continue;
      if (g == Region::dilute) {
        ++st.cells;
        continue;
      }
      if (!c.valid) continue;
      ++st.cells;
      st.selected += c.selected;
      const double i = c.inv.inertial, law = ms + (m2 - ms) * i / (i + i0);
      ss += std::pow((c.inv.mu - law) / law, 2);
      angle.push_back(c.inv.misalignment_deg);
      inertial.push_back(i);
    }
    st.rms_relative = g != Region::dilute && st.cells ? std::sqrt(ss / st.cells) : kNaN;
    st.median_misalignment_deg = median(angle);
    st.median_inertial = median(inertial);
    r.regions.push_back(st);
  }
  return r;
}

} // namespace chute::calibration
