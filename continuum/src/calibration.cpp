#include "chute/continuum/calibration.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <sstream>
#include <toml++/toml.h>

#include "chute/common/error.hpp"

namespace chute::continuum {
namespace {

namespace paper = chute::laws::paper;

std::string fmt(double v) {
  std::ostringstream os;
  os.precision(10);
  os << v;
  return os.str();
}

std::string hydrostatic_note() {
  const chute::laws::WallLoad w;
  return "wall_load: hydrostatic default lambda = H/(phi W), phi = " + fmt(w.phi) +
         ", c0 = " + fmt(w.c0) + ", c1 = " + fmt(w.c1);
}

constexpr const char* kRheologyNote =
    "rheology: default mu(I) (mu_s 0.38, mu_2 0.64, I0 0.279, eps 1e-3; used by the transverse "
    "model only)";

// One table of a calibration file, with the file name for messages.
struct Table {
  const toml::table* t;
  std::string file;
  std::string name;

  double number(const char* key) const {
    const toml::node* n = t->get(key);
    if (!n)
      throw InputError(file + ": [" + name + "] has no '" + key + "' (required in this table)");
    auto v = n->value<double>();
    if (!v || !std::isfinite(*v))
      throw InputError(file + ": [" + name + "] " + key + " is not a finite number");
    return *v;
  }
  double number_in(const char* key, double lo, double hi, const char* allowed) const {
    const double v = number(key);
    if (!(v >= lo && v <= hi))
      throw InputError(out_of_range_message(file + ": [" + name + "] " + key, fmt(v), allowed));
    return v;
  }
};

chute::laws::WallFriction read_friction(const Table& t) {
  chute::laws::WallFriction f;
  f.mu_min = t.number_in("mu_min", 0.0, 10.0, "[0, 10]");
  f.fr0 = t.number_in("fr0", 1e-12, 1e12, "(0, 1e12]");
  f.mu_sat = t.number_in("mu_sat", f.mu_min, 10.0, "[mu_min, 10]");
  return f;
}

// The keys a calibration file may hold: what calibration_toml (calibration/src/output.cpp)
// writes, and [rheology], written by hand or by `chute calibrate rheology`. Anything else is a misspelling or another tool's file.
const std::vector<std::string> kTopKeys = {"format",  "format_version", "code_version",
                                           "created", "command",        "runs"};
const std::vector<std::string> kFrictionKeys = {
    "mu_min",        "mu_min_stderr", "fr0",      "fr0_stderr", "mu_sat",
    "mu_sat_stderr", "mu_sat_fixed",  "chi2_dof", "n_points",   "covariance"};
const std::vector<std::pair<std::string, std::vector<std::string>>> kTables = {
    {"friction", kFrictionKeys},
    {"friction_basal", kFrictionKeys},
    {"friction_wall", kFrictionKeys},
    {"scaling",
     {"alpha", "alpha_stderr", "a", "a_stderr", "b", "b_stderr", "chi2_dof", "n_points"}},
    {"boundary_velocity",
     {"alpha", "alpha_stderr", "basal_slope", "basal_slope_stderr", "basal_intercept",
      "basal_intercept_stderr", "basal_chi2_dof", "basal_n_points", "wall_slope",
      "wall_slope_stderr", "wall_intercept", "wall_intercept_stderr", "wall_chi2_dof",
      "wall_n_points"}},
    {"wall_velocity",
     {"form", "r0", "r0_stderr", "f1", "f1_stderr", "covariance", "chi2_dof", "n_points"}},
    {"slip", {"slope", "slope_stderr", "intercept", "intercept_stderr", "chi2_dof", "n_points"}},
    {"wall_load",
     {"form", "phi", "c0", "c0_stderr", "c1", "c1_stderr", "p", "p_stderr", "K", "K_stderr", "a",
      "a_stderr", "chi2_dof", "n_points"}},
    {"rheology", {"mu_s", "mu_2", "i0", "shear_rate_reg"}},
    {"transverse_stress",
     {"form", "a", "a_stderr", "b", "b_stderr", "covariance", "chi2_dof", "n_points"}},
};

std::string join(const std::vector<std::string>& v, const char* open, const char* close) {
  std::string out;
  for (const auto& k : v) out += (out.empty() ? "" : ", ") + (open + k + close);
  return out;
}

const char* node_kind(const toml::node& n) {
  switch (n.type()) {
  case toml::node_type::table:
    return "a table";
  case toml::node_type::array:
    return "an array";
  case toml::node_type::string:
    return "a string";
  case toml::node_type::integer:
    return "an integer";
  case toml::node_type::floating_point:
    return "a number";
  case toml::node_type::boolean:
    return "a boolean";
  default:
    return "a date or time";
  }
}

/// Every key of the file is known and every table is a table: a misspelt [friction_wal] would
/// otherwise leave the paper's values in place without a word.
void check_keys(const toml::table& root, const std::string& path) {
  std::vector<std::string> tables;
  for (const auto& [name, keys] : kTables) tables.push_back(name);
  for (const auto& [k, node] : root) {
    const std::string key(k.str());
    if (std::find(kTopKeys.begin(), kTopKeys.end(), key) != kTopKeys.end()) continue;
    auto it =
        std::find_if(kTables.begin(), kTables.end(), [&](const auto& t) { return t.first == key; });
    if (it == kTables.end())
      throw InputError(path + ": unknown " +
                       (node.is_table() ? "table [" + key + "]" : "key '" + key + "'") +
                       "; allowed tables: " + join(tables, "[", "]") +
                       "; allowed keys: " + join(kTopKeys, "", ""));
    if (!node.is_table())
      throw InputError(path + ": " + key + " is " + node_kind(node) + "; expected a table [" + key +
                       "]");
    for (const auto& [sub, value] : *node.as_table()) {
      const std::string name(sub.str());
      if (std::find(it->second.begin(), it->second.end(), name) == it->second.end())
        throw InputError(path + ": [" + key + "] has an unknown key '" + name +
                         "'; allowed: " + join(it->second, "", ""));
    }
  }
}

} // namespace

const char* to_string(TransverseStress::Form f) noexcept {
  return f == TransverseStress::Form::viscous ? "viscous" : "mu_i";
}

Calibration paper_calibration() {
  Calibration c;
  c.source = "paper";
  // The paper's constants (chute/laws/paper.hpp): one mu(Fr) for base and side walls, the V_L
  // law with A and B swapped, V_b = V_w = V_L / H^alpha, the slip law.
  c.friction_basal = {paper::mu_min, paper::mu_sat, paper::fr0};
  c.friction_wall = c.friction_basal;
  c.scaling = {paper::alpha, paper::a, paper::b};
  c.basal_velocity = {paper::boundary_slope, paper::boundary_intercept, paper::alpha};
  c.wall_velocity.linear = c.basal_velocity;
  c.slip = {paper::slip_slope, paper::slip_intercept};
  c.wall_load = {}; // hydrostatic
  c.notes = {"paper: scaling constants A, B taken swapped (a = " + fmt(paper::a) +
                 ", b = " + fmt(paper::b) + ") so V_L rises with theta",
             hydrostatic_note(), kRheologyNote};
  return c;
}

Calibration read_calibration(const std::string& path) {
  if (!std::filesystem::exists(path))
    throw InputError("--calib " + path + ": no such file (give a calibration file or 'paper')");
  toml::table root;
  try {
    root = toml::parse_file(path);
  } catch (const toml::parse_error& e) {
    std::ostringstream os;
    os << path << ": not valid TOML: " << e.description() << " (line " << e.source().begin.line
       << ")";
    throw InputError(os.str());
  }
  const auto format = root["format"].value<std::string>();
  if (!format || *format != "chute-calibration")
    throw InputError(path + ": format = \"" + format.value_or("") +
                     "\" is not a calibration file; expected format = \"chute-calibration\"");
  const auto version = root["format_version"].value<int64_t>();
  if (!version) throw InputError(path + ": has no format_version");
  if (*version > 1 || *version < 1)
    throw InputError(out_of_range_message(path + ": format_version", std::to_string(*version),
                                          "1 (this chute reads version 1)"));

  check_keys(root, path);

  Calibration c = paper_calibration();
  c.source = path;
  c.notes.clear();
  auto table = [&](const char* name) -> const toml::table* { return root[name].as_table(); };

  if (const auto* t = table("friction")) {
    c.friction_basal = c.friction_wall = read_friction({t, path, "friction"});
  } else {
    c.notes.emplace_back("friction: absent; paper default mu_min " + fmt(paper::mu_min) + ", fr0 " +
                         fmt(paper::fr0) + ", mu_sat " + fmt(paper::mu_sat));
  }
  if (const auto* t = table("friction_basal"))
    c.friction_basal = read_friction({t, path, "friction_basal"});
  if (const auto* t = table("friction_wall"))
    c.friction_wall = read_friction({t, path, "friction_wall"});

  if (const auto* t = table("scaling")) {
    Table s{t, path, "scaling"};
    c.scaling.alpha = s.number_in("alpha", -5.0, 5.0, "[-5, 5]");
    c.scaling.a = s.number("a");
    c.scaling.b = s.number("b");
  } else {
    c.notes.emplace_back("scaling: absent; paper default (alpha " + fmt(paper::alpha) + ", a " +
                         fmt(paper::a) + ", b " + fmt(paper::b) + "), reference only");
  }

  if (const auto* t = table("boundary_velocity")) {
    Table s{t, path, "boundary_velocity"};
    const double alpha = s.number_in("alpha", -5.0, 5.0, "[-5, 5]");
    c.basal_velocity = {s.number_in("basal_slope", 1e-9, 1e9, "(0, 1e9]"),
                        s.number("basal_intercept"), alpha};
    c.wall_velocity.linear = {s.number_in("wall_slope", 1e-9, 1e9, "(0, 1e9]"),
                              s.number("wall_intercept"), alpha};
  } else {
    c.notes.emplace_back("boundary_velocity: absent; paper default V_b = V_w = V_L / H^" +
                         fmt(paper::alpha) + " (slope " + fmt(paper::boundary_slope) +
                         ", intercept " + fmt(paper::boundary_intercept) + ")");
  }

  // [wall_velocity] names the side-wall velocity's form once; without it the wall line of
  // [boundary_velocity] (or its default) is used, as before.
  if (const auto* t = table("wall_velocity")) {
    Table s{t, path, "wall_velocity"};
    const auto form = (*t)["form"].value<std::string>();
    if (!form || *form != "froude_saturating")
      throw InputError(path + ": [wall_velocity] form = \"" + form.value_or("") +
                       "\" is not known; allowed: \"froude_saturating\" (the linear form is "
                       "[boundary_velocity]'s wall_slope, wall_intercept)");
    c.wall_velocity.form = chute::laws::WallVelocity::Form::froude_saturating;
    c.wall_velocity.saturating.r0 = s.number_in("r0", 0.0, 1.0, "[0, 1]");
    c.wall_velocity.saturating.f1 = s.number_in("f1", 1e-9, 1e9, "(0, 1e9]");
  }

  if (const auto* t = table("slip")) {
    Table s{t, path, "slip"};
    c.slip = {s.number("slope"), s.number("intercept")};
  }

  if (const auto* t = table("wall_load")) {
    Table s{t, path, "wall_load"};
    const auto form = (*t)["form"].value<std::string>();
    // The form is chosen here, once: every form is the kernel WallLoad (closures.hpp).
    if (form && *form == "hydrostatic_power") {
      c.wall_load.phi = s.number_in("phi", 1e-6, 1.0, "(0, 1]");
      c.wall_load.c0 = s.number_in("c0", 0.0, 1e6, "[0, 1e6]");
      c.wall_load.c1 = s.number_in("c1", -1e6, 1e6, "[-1e6, 1e6]");
      c.wall_load.p = s.number_in("p", -10.0, 10.0, "[-10, 10]");
    } else if (form && *form == "moment_expansion") {
      chute::laws::WallLoadExpansion e;
      e.phi = s.number_in("phi", 1e-6, 1.0, "(0, 1]");
      e.k = s.number_in("K", 0.0, 1e6, "[0, 1e6]");
      e.a = s.number_in("a", 0.0, 1e6, "[0, 1e6]");
      c.wall_load = e.as_power();
    } else {
      throw InputError(path + ": [wall_load] form = \"" + form.value_or("") +
                       "\" is not known; allowed: \"hydrostatic_power\", \"moment_expansion\"");
    }
  } else {
    c.notes.emplace_back(hydrostatic_note());
  }

  // [transverse_stress] picks the transverse model's stress closure; without it (older files)
  // the mu(I) of [rheology] or its default is used, as before.
  bool viscous = false;
  if (const auto* t = table("transverse_stress")) {
    Table s{t, path, "transverse_stress"};
    const auto form = (*t)["form"].value<std::string>();
    if (!form || (*form != "viscous" && *form != "mu_i"))
      throw InputError(path + ": [transverse_stress] form = \"" + form.value_or("") +
                       "\" is not known; allowed: \"viscous\", \"mu_i\"");
    if (*form == "viscous") {
      viscous = true;
      c.transverse_stress.form = TransverseStress::Form::viscous;
      c.transverse_stress.a = s.number_in("a", 0.0, 1e6, "[0, 1e6]");
      c.transverse_stress.b = s.number_in("b", 0.0, 1e6, "[0, 1e6]");
      if (!(c.transverse_stress.a > 0.0 || c.transverse_stress.b > 0.0))
        throw InputError(path + ": [transverse_stress] a = 0 and b = 0: the viscous form needs " +
                         "a > 0 or b > 0 (a zero viscosity leaves the width uncoupled)");
    }
  }

  if (const auto* t = table("rheology")) {
    Table s{t, path, "rheology"};
    c.rheology.mu_s = s.number_in("mu_s", 0.0, 10.0, "[0, 10]");
    c.rheology.mu_2 = s.number_in("mu_2", c.rheology.mu_s, 10.0, "[mu_s, 10]");
    c.rheology.i0 = s.number_in("i0", 1e-9, 1e9, "(0, 1e9]");
    if (t->contains("shear_rate_reg"))
      c.rheology.shear_rate_reg = s.number_in("shear_rate_reg", 1e-12, 1.0, "(0, 1]");
  } else if (!viscous) {
    c.notes.emplace_back(kRheologyNote);
  }
  return c;
}

Calibration load_calibration(const std::string& spec) {
  return spec == "paper" ? paper_calibration() : read_calibration(spec);
}

} // namespace chute::continuum
