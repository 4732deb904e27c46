#include <algorithm>
#include "chute/calibration/output.hpp"

#include "chute/common/json.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <iomanip>
#include <sstream>

#include "chute/common/error.hpp"
#include "chute/common/provenance.hpp"
#include "chute/common/version.hpp"

namespace chute::calibration {

// ---------------------------------------------------------------- JSON
std::string Json::quote(const std::string& s) { return json_string(s); }
std::string Json::num(double v) { return json_number(v, 17); }

void Json::sep(const std::string& key) {
  if (!first_.back()) out_ += ",";
  first_.back() = false;
  if (!key.empty()) out_ += quote(key) + ":";
}
Json& Json::begin_object(const std::string& key) {
  sep(key);
  out_ += "{";
  first_.push_back(true);
  return *this;
}
Json& Json::end_object() {
  out_ += "}";
  first_.pop_back();
  return *this;
}
Json& Json::begin_array(const std::string& key) {
  sep(key);
  out_ += "[";
  first_.push_back(true);
  return *this;
}
Json& Json::end_array() {
  out_ += "]";
  first_.pop_back();
  return *this;
}
Json& Json::number(const std::string& key, double v) {
  sep(key);
  out_ += num(v);
  return *this;
}
Json& Json::integer(const std::string& key, long long v) {
  sep(key);
  out_ += std::to_string(v);
  return *this;
}
Json& Json::boolean(const std::string& key, bool v) {
  sep(key);
  out_ += v ? "true" : "false";
  return *this;
}
Json& Json::string(const std::string& key, const std::string& v) {
  sep(key);
  out_ += quote(v);
  return *this;
}
Json& Json::numbers(const std::string& key, const std::vector<double>& v) {
  begin_array(key);
  for (double x : v) number("", x);
  return end_array();
}
Json& Json::strings(const std::string& key, const std::vector<std::string>& v) {
  begin_array(key);
  for (const auto& x : v) string("", x);
  return end_array();
}
Json& Json::raw(const std::string& key, const std::string& json) {
  sep(key);
  out_ += json;
  return *this;
}

std::string status_word(const FitResult& r) {
  // Non-identifiability is the root cause when both hold (a solver stalls on a flat direction).
  if (!r.identifiable) return "not identifiable";
  if (!r.converged) return "not converged";
  return "ok";
}

PaperValues paper_friction() {
  return {{"mu_min", paper::mu_min}, {"fr0", paper::fr0}, {"mu_sat", paper::mu_sat}};
}
PaperValues paper_scaling() {
  return {{"alpha", paper::alpha}, {"a", paper::a}, {"b", paper::b}};
}

void fit_to_json(Json& j, const FitResult& r, const PaperValues& paper) {
  j.string("model", r.model);
  for (const auto& p : r.params) {
    j.number(p.name, p.value);
    j.number(p.name + "_stderr", p.stderr_);
    j.boolean(p.name + "_fixed", p.fixed);
  }
  j.number("chi2", r.chi2).number("chi2_dof", r.chi2_dof);
  j.integer("n_points", (long long)r.n_points).integer("dof", (long long)r.dof);
  j.string("status", status_word(r))
      .boolean("converged", r.converged)
      .boolean("identifiable", r.identifiable);
  j.string("gsl_status", r.status).string("reason", r.reason).string("method", r.method);
  j.integer("iterations", (long long)r.iterations).number("condition_number", r.condition_number);
  std::vector<std::string> order;
  for (const auto& p : r.params) order.push_back(p.name);
  j.strings("parameter_order", order);
  j.begin_array("covariance");
  const std::size_t n = r.params.size();
  for (std::size_t i = 0; i < n; ++i)
    j.numbers(
        "", std::vector<double>(r.covariance.begin() + i * n, r.covariance.begin() + (i + 1) * n));
  j.end_array();
  j.numbers("residuals", r.residuals).numbers("normalized_residuals", r.normalized_residuals);
  j.strings("warnings", r.warnings).strings("problems", r.problems);
  j.begin_object("paper");
  for (const auto& [k, v] : paper) j.number(k, v);
  j.end_object();
}

// ---------------------------------------------------------------- text
namespace {
std::string g(double v, int prec = 5) {
  if (std::isinf(v)) return "inf";
  if (std::isnan(v)) return "nan";
  std::ostringstream os;
  os << std::setprecision(prec) << v;
  return os.str();
}
} // namespace

void print_fit(std::ostream& os, const FitResult& r, const PaperValues& paper) {
  os << r.model << ": " << r.n_points << " points, " << r.dof << " dof\n";
  os << "  " << std::left << std::setw(12) << "parameter" << std::setw(14) << "fit" << std::setw(14)
     << "stderr"
     << "paper\n";
  for (const auto& p : r.params) {
    auto it = paper.find(p.name);
    os << "  " << std::setw(12) << p.name << std::setw(14) << g(p.value) << std::setw(14)
       << (p.fixed ? "(fixed)" : g(p.stderr_, 3)) << (it == paper.end() ? "-" : g(it->second))
       << "\n";
  }
  os << std::right;
  os << "  chi2/dof = " << g(r.chi2_dof, 4) << ", condition number " << g(r.condition_number, 3)
     << ", " << r.method << ", " << r.iterations << " iterations; " << r.reason << "\n";
  os << "  status: " << status_word(r) << "\n";
  for (const auto& p : r.problems) os << "  problem: " << p << "\n";
  for (const auto& w : r.warnings) os << "  warning: " << w << "\n";
}

void print_skipped(std::ostream& os, const std::vector<SkippedInput>& skipped) {
  if (skipped.empty()) return;
  os << "skipped (" << skipped.size() << "):\n";
  for (const auto& s : skipped) os << "  " << s.source << ": " << s.reason << "\n";
}

// ---------------------------------------------------------------- TOML
Provenance Provenance::current(const std::vector<std::string>& inputs) {
  Provenance p;
  p.code_version = std::string(kVersion) + " (" + kGitVersion + ")";
  p.created = utc_now_iso();
  p.command = command_line();
  p.runs = inputs;
  return p;
}

namespace {
std::string tq(const std::string& s) {
  return Json::quote(s);
} // TOML basic strings escape alike

std::string tn(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  std::string s = buf;
  // TOML needs a float to look like one ("1" would be an integer).
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
  return s;
}

void toml_fit_keys(std::ostream& os, const FitResult& r, const std::vector<std::string>& names,
                   const std::string& prefix = "") {
  for (const auto& n : names) {
    const auto& p = r.param(n);
    os << prefix << n << " = " << tn(p.value) << "\n";
    os << prefix << n << "_stderr = " << tn(p.stderr_) << "\n";
  }
}

void toml_stats(std::ostream& os, const FitResult& r) {
  os << "chi2_dof = " << tn(r.chi2_dof) << "\n";
  os << "n_points = " << r.n_points << "\n";
}

void toml_comments(std::ostream& os, const FitResult& r) {
  os << "# " << r.model << ": " << status_word(r) << ", " << r.method << ", " << r.reason << "\n";
  for (const auto& w : r.warnings) os << "# warning: " << w << "\n";
}

void toml_friction(std::ostream& os, const char* table, const FitResult& r) {
  os << "\n[" << table << "]\n";
  toml_comments(os, r);
  toml_fit_keys(os, r, {"mu_min", "fr0", "mu_sat"});
  os << "mu_sat_fixed = " << (r.param("mu_sat").fixed ? "true" : "false") << "\n";
  toml_stats(os, r);
  os << "covariance = [";
  for (std::size_t i = 0; i < 3; ++i) {
    os << (i ? ", [" : "[");
    for (std::size_t j = 0; j < 3; ++j) os << (j ? ", " : "") << tn(r.covariance[i * 3 + j]);
    os << "]";
  }
  os << "]  # row-major, order mu_min, fr0, mu_sat\n";
}

void omitted(std::ostream& os, const char* table, const std::optional<FitResult>& r) {
  if (!r) return;
  os << "\n# [" << table << "] omitted: " << r->model << " is " << status_word(*r) << "\n";
  for (const auto& p : r->problems) os << "#   " << p << "\n";
}
} // namespace

std::string calibration_toml(const Closures& c, const Provenance& prov) {
  std::ostringstream os;
  os << "# chute calibration file: closures of the reduced model fitted to DEM run summaries.\n";
  os << "# Units D = m = g = 1. Tables absent below fall back to the reader's documented "
        "default.\n";
  os << "format = \"chute-calibration\"\n";
  os << "format_version = 1\n";
  os << "code_version = " << tq(prov.code_version) << "\n";
  os << "created = " << tq(prov.created) << "\n";
  os << "command = " << tq(prov.command) << "\n";
  os << "runs = [";
  for (std::size_t i = 0; i < prov.runs.size(); ++i) os << (i ? ", " : "") << tq(prov.runs[i]);
  os << "]\n";
  for (const auto& n : c.notes) os << "# note: " << n << "\n";
  if (c.collapse) os << "# " << c.collapse->summary << "\n";

  if (c.friction && c.friction->ok())
    toml_friction(os, "friction", *c.friction);
  else
    omitted(os, "friction", c.friction);
  if (c.friction_basal && c.friction_basal->ok())
    toml_friction(os, "friction_basal", *c.friction_basal);
  else
    omitted(os, "friction_basal", c.friction_basal);
  if (c.friction_wall && c.friction_wall->ok())
    toml_friction(os, "friction_wall", *c.friction_wall);
  else
    omitted(os, "friction_wall", c.friction_wall);

  if (c.scaling && c.scaling->ok()) {
    os << "\n[scaling]  # V_L = H^alpha (a + b sin theta)\n";
    toml_comments(os, *c.scaling);
    toml_fit_keys(os, *c.scaling, {"alpha", "a", "b"});
    toml_stats(os, *c.scaling);
  } else {
    omitted(os, "scaling", c.scaling);
  }

  const bool vb = c.boundary_basal && c.boundary_basal->ok(),
             vw = c.boundary_wall && c.boundary_wall->ok();
  if (vb && vw) { // the reader takes the basal and wall relations together
    os << "\n[boundary_velocity]  # V_boundary = slope V_L / H^alpha + intercept\n";
    if (vb) toml_comments(os, *c.boundary_basal);
    if (vw) toml_comments(os, *c.boundary_wall);
    os << "alpha = " << tn(c.alpha_used) << "\n";
    const double as = (c.scaling && c.scaling->ok()) ? c.scaling->stderr_of("alpha") : 0.0;
    os << "alpha_stderr = " << tn(as) << "\n";
    if (vb) {
      toml_fit_keys(os, *c.boundary_basal, {"slope", "intercept"}, "basal_");
      os << "basal_chi2_dof = " << tn(c.boundary_basal->chi2_dof) << "\n";
      os << "basal_n_points = " << c.boundary_basal->n_points << "\n";
    }
    if (vw) {
      toml_fit_keys(os, *c.boundary_wall, {"slope", "intercept"}, "wall_");
      os << "wall_chi2_dof = " << tn(c.boundary_wall->chi2_dof) << "\n";
      os << "wall_n_points = " << c.boundary_wall->n_points << "\n";
    }
  }
  if (!vb) omitted(os, "boundary_velocity (basal relation)", c.boundary_basal);
  if (!vw) omitted(os, "boundary_velocity (wall relation)", c.boundary_wall);
  if (vb != vw)
    os << "# [boundary_velocity] omitted: it needs both the basal and the wall relation\n";

  if (c.wall_velocity && c.wall_velocity->ok()) {
    const FitResult& w = *c.wall_velocity;
    os << "\n[wall_velocity]  # replaces the wall line of [boundary_velocity]: "
          "Fr_w = Fr_L (r0 + (1 - r0) Fr_L^2/(Fr_L^2 + f1^2)), Fr = V/sqrt(g H cos theta)\n";
    toml_comments(os, w);
    os << "form = \"froude_saturating\"\n";
    toml_fit_keys(os, w, {"r0", "f1"});
    os << "covariance = [[" << tn(w.covariance[0]) << ", " << tn(w.covariance[1]) << "], ["
       << tn(w.covariance[2]) << ", " << tn(w.covariance[3]) << "]]  # order r0, f1\n";
    toml_stats(os, w);
  } else {
    omitted(os, "wall_velocity", c.wall_velocity);
  }

  if (c.slip && c.slip->ok()) {
    os << "\n[slip]  # Fr_b = slope g_b/sqrt(T_b) + intercept\n";
    toml_comments(os, *c.slip);
    toml_fit_keys(os, *c.slip, {"slope", "intercept"});
    toml_stats(os, *c.slip);
  } else {
    omitted(os, "slip", c.slip);
  }

  const auto& wp = c.wall_load ? c.wall_load->params : std::vector<Parameter>{};
  const bool expansion =
      std::any_of(wp.begin(), wp.end(), [](const Parameter& q) { return q.name == "K"; });
  if (c.wall_load && c.wall_load->ok() && expansion) {
    os << "\n[wall_load]  # lambda = 2 K z_cm / W, z_cm = H/(2 phi) + a V_L^2/(g cos theta)\n";
    toml_comments(os, *c.wall_load);
    os << "form = \"moment_expansion\"\n";
    os << "phi = " << tn(c.wall_load->value("phi")) << "\n";
    toml_fit_keys(os, *c.wall_load, {"K", "a"});
    toml_stats(os, *c.wall_load);
  } else if (c.wall_load && c.wall_load->ok()) {
    os << "\n[wall_load]  # lambda = H/(phi W) (c0 + c1 Fr^p), Fr = V_L/sqrt(g H cos theta)\n";
    toml_comments(os, *c.wall_load);
    os << "form = \"hydrostatic_power\"\n";
    os << "phi = " << tn(c.wall_load->value("phi")) << "\n";
    toml_fit_keys(os, *c.wall_load, {"c0", "c1", "p"});
    toml_stats(os, *c.wall_load);
  } else {
    omitted(os, "wall_load", c.wall_load);
  }

  if (c.transverse_viscosity && c.transverse_viscosity->ok()) {
    const FitResult& t = *c.transverse_viscosity;
    os << "\n[transverse_stress]  # transverse model: T = eta du/dy, "
          "eta = H D (a sqrt(g H cos theta) + b |u|)\n";
    toml_comments(os, t);
    os << "form = \"viscous\"\n";
    toml_fit_keys(os, t, {"a", "b"});
    os << "covariance = [[" << tn(t.covariance[0]) << ", " << tn(t.covariance[1]) << "], ["
       << tn(t.covariance[2]) << ", " << tn(t.covariance[3]) << "]]  # order a, b\n";
    toml_stats(os, t);
  } else {
    omitted(os, "transverse_stress", c.transverse_viscosity);
  }
  return os.str();
}

void write_calibration_text(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp);
    if (!out) throw InputError("cannot write calibration file '" + path + "'");
    out << text;
    if (!out) throw InputError("cannot write calibration file '" + path + "'");
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    throw InputError("cannot write calibration file '" + path + "'");
  }
}

void write_calibration_file(const std::string& path, const Closures& c, const Provenance& prov) {
  write_calibration_text(path, calibration_toml(c, prov));
}

} // namespace chute::calibration
