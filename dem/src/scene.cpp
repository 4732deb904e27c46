// Scene loading and validation. The schema is one table (kSchema): adding a key is adding a row.
#include "chute/dem/scene.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <sstream>
// toml++ 3.3 asserts (debug builds only) on some malformed keys that its parser then reports as
// a parse error anyway; our mutation fuzzer found one ('*' as a key start). The error path is
// what we want in every build type, so the assertion is disabled here.
#ifndef TOML_ASSERT
#define TOML_ASSERT(expr) static_cast<void>(0)
#endif
#include <toml++/toml.h>

#include "chute/common/error.hpp"
#include "chute/dem/units.hpp"
#include "default_scene_text.hpp"

namespace chute::dem {
namespace {

enum class Kind { Real, Integer, Bool, String, StringList, RealOrPeriodic };

struct KeySpec {
  const char* key;
  Kind kind;
  const char* default_value; // TOML literal; "" = optional (absent by default)
  double lo, hi;             // numeric range
  bool lo_open, hi_open;
  std::vector<std::string> choices; // allowed strings (String, StringList)
  const char* doc;
};

constexpr double kInf = std::numeric_limits<double>::infinity();

const std::vector<KeySpec>& schema() {
  static const std::vector<KeySpec> s = {
      {"geometry.length", Kind::Real, "20.0", 0, 1e6, true, false, {}, "channel length L (periodic along x) [D]"},
      {"geometry.width", Kind::RealOrPeriodic, "68.0", 0, 1e6, true, false, {}, "width W between the side walls [D], or \"periodic\" (no side walls)"},
      {"geometry.y_period", Kind::Real, "68.0", 0, 1e6, true, false, {}, "period in y when geometry.width = \"periodic\" [D]"},
      {"geometry.holdup", Kind::Real, "6.0", 0, 1e4, true, false, {}, "holdup H = N (pi/6)/(L W) [D]"},
      {"geometry.angle_deg", Kind::Real, "27.0", -90, 90, true, true, {}, "inclination theta [deg]; gravity g(sin th, 0, -cos th)"},
      {"grain.restitution", Kind::Real, "0.972", 0, 1, true, false, {}, "grain-grain normal restitution e_n"},
      {"grain.tangential_restitution", Kind::Real, "0.25", -1, 1, true, false, {}, "grain-grain tangential restitution beta_0 of a sticking impact"},
      {"grain.friction", Kind::Real, "0.33", 0, 100, false, false, {}, "grain-grain Coulomb friction mu"},
      {"grain.kt_over_kn", Kind::Real, "", 0, 100, false, false, {}, "expert: grain-grain k_t/k_n (instead of from beta_0)"},
      {"grain.gamma_n", Kind::Real, "", 0, 1e9, false, false, {}, "expert: grain-grain gamma_n, force m_eff gamma_n v_n (instead of from e_n)"},
      {"grain.gamma_t", Kind::Real, "", 0, 1e9, false, false, {}, "expert: grain-grain gamma_t, force m_eff gamma_t v_t"},
      {"wall.restitution", Kind::Real, "0.8", 0, 1, true, false, {}, "grain-wall normal restitution"},
      {"wall.tangential_restitution", Kind::Real, "0.25", -1, 1, true, false, {}, "grain-wall beta_0"},
      {"wall.friction", Kind::Real, "0.593", 0, 100, false, false, {}, "grain-wall Coulomb friction"},
      {"wall.kt_over_kn", Kind::Real, "", 0, 100, false, false, {}, "expert: grain-wall k_t/k_n"},
      {"wall.gamma_n", Kind::Real, "", 0, 1e9, false, false, {}, "expert: grain-wall gamma_n"},
      {"wall.gamma_t", Kind::Real, "", 0, 1e9, false, false, {}, "expert: grain-wall gamma_t"},
      {"contact.stiffness", Kind::Real, "2e5", 0, 1e10, true, false, {}, "k_n of grain-grain contacts [m g/D]"},
      {"contact.wall_stiffness", Kind::Real, "", 0, 1e10, true, false, {}, "k_n of grain-wall contacts (default: contact.stiffness)"},
      {"contact.steps_per_collision", Kind::Real, "50", 5, 1e5, false, false, {}, "dt = t_c,min / steps_per_collision"},
      {"contact.dt", Kind::Real, "", 0, kInf, true, false, {}, "explicit time step; must be <= t_c,min/5 (stability)"},
      {"contact.skin", Kind::Real, "0.2", 0, 2, true, false, {}, "Verlet-list skin [D]"},
      {"contact.near_skin", Kind::Real, "0.02", 0, 2, false, false, {}, "skin of the near list, the Verlet entries within it of touching, which the force loop scans between its refreshes [D]; 0: scan the whole Verlet list every step (same results, the cost only)"},
      {"contact.limit_damping", Kind::Bool, "true", 0, 0, false, false, {}, "clamp the normal force at zero (no attractive dashpot force at separation; LAMMPS limit_damping)"},
      {"contact.force_loop", Kind::String, "\"auto\"", 0, 0, false, false, {"auto", "general"}, "auto: the variant the scene's effects need; general: always the full frictional loop (tests)"},
      {"contact.calibrate_discrete", Kind::Bool, "true", 0, 0, false, false, {}, "tune gamma_n and k_t so the measured e_n, beta_0 at this dt equal the targets"},
      {"run.duration", Kind::Real, "2.0", 0, 1e9, true, false, {}, "simulated time (mode = \"duration\") [sqrt(D/g)]"},
      {"run.seed", Kind::Integer, "1", 0, 9.2e18, false, false, {}, "random seed of the initial packing"},
      {"run.mode", Kind::String, "\"duration\"", 0, 0, false, false, {"duration", "until_steady"}, "run for run.duration, or until steady then average over run.average_window"},
      {"run.max_duration", Kind::Real, "5000.0", 0, 1e9, true, false, {}, "cap on simulated time in until_steady mode"},
      {"run.average_window", Kind::Real, "30.0", 0, 1e9, true, false, {}, "averaging window after the steady state (paper: 30)"},
      {"run.checkpoint_interval", Kind::Real, "50.0", 0, 1e9, false, false, {}, "simulated time between checkpoints (0: off)"},
      {"run.checkpoint_wall_seconds", Kind::Real, "600.0", 0, 1e9, false, false, {}, "wall-clock seconds between checkpoints (0: off)"},
      {"run.steady_tolerance", Kind::Real, "0.01", 0, 1, true, false, {}, "steady when block averages of V_L and E_k drift less than this (relative)"},
      {"run.steady_window", Kind::Real, "100.0", 0, 1e9, true, false, {}, "window of the steady-state detector [time]"},
      {"run.threads", Kind::Integer, "0", 0, 4096, false, false, {}, "OpenMP threads (0: OpenMP default)"},
      {"run.progress_interval", Kind::Real, "30.0", 0, 1e9, true, false, {}, "seconds between progress lines when not on a terminal (a terminal gets one updating line)"},
      {"output.series_interval", Kind::Real, "0.5", 0, 1e9, true, false, {}, "time between time-series samples"},
      {"output.snapshot_interval", Kind::Real, "0.0", 0, 1e9, false, false, {}, "time between particle snapshots (0: final only)"},
      {"output.sample_interval", Kind::Real, "0.05", 0, 1e9, true, false, {}, "time between diagnostic samples in the averaging window"},
      {"output.diagnostics", Kind::StringList, "[\"fields\", \"profiles\", \"order\", \"boundaries\"]", 0, 0, false, false, {"fields", "profiles", "order", "boundaries", "energy_ledger"}, "diagnostics to compute"},
      {"output.field_dy", Kind::Real, "0.5", 0, 100, true, false, {}, "cross-section grid spacing in y [D]"},
      {"output.field_dz", Kind::Real, "0.1", 0, 100, true, false, {}, "cross-section grid spacing in z [D]"},
      {"output.field_zmax", Kind::Real, "40.0", 0, 1e6, true, false, {}, "top of the cross-section grid [D]"},
      {"output.cg_kernel", Kind::String, "\"gaussian\"", 0, 0, false, false, {"gaussian", "bins"}, "coarse-graining kernel (Weinhart et al. 2012) or plain bins"},
      {"output.cg_width", Kind::Real, "0.1", 0, 100, true, false, {}, "Gaussian kernel width w [D]"},
      {"output.cg_cutoff", Kind::Real, "3.0", 0, 100, true, false, {}, "kernel cut-off in units of w"},
      {"initial.lammps_data", Kind::String, "", 0, 0, false, false, {}, "start from this LAMMPS data file (atom_style sphere)"},
      {"initial.run_file", Kind::String, "", 0, 0, false, false, {}, "start from the checkpoint of this chute run file (grains, spins, contact springs): a continuation at another stiffness or angle; the clock starts at 0, /initial records the source"},
      {"initial.speed", Kind::Real, "0.5", 0, 1e4, false, false, {}, "rms speed of the random initial velocities [sqrt(gD)]"},
      {"limits.max_overlap", Kind::Real, "0.1", 0, 1, true, false, {}, "tripwire: largest overlap [D]"},
      {"limits.max_speed", Kind::Real, "500.0", 0, 1e9, true, false, {}, "tripwire: largest speed [sqrt(gD)]"},
  };
  return s;
}

std::string range_text(const KeySpec& k) {
  std::ostringstream os;
  switch (k.kind) {
  case Kind::Bool: return "true or false";
  case Kind::String:
  case Kind::StringList: {
    if (k.choices.empty()) return "a string";
    os << (k.kind == Kind::StringList ? "a list of " : "one of ");
    for (size_t i = 0; i < k.choices.size(); ++i) os << (i ? ", " : "") << '"' << k.choices[i] << '"';
    return os.str();
  }
  default: break;
  }
  os << (k.lo_open ? "(" : "[") << k.lo << ", ";
  if (std::isinf(k.hi)) os << "inf)";
  else os << k.hi << (k.hi_open ? ")" : "]");
  if (k.kind == Kind::Integer) os << " (integer)";
  if (k.kind == Kind::RealOrPeriodic) os << " or \"periodic\"";
  return os.str();
}

std::string node_text(const toml::node& n) {
  std::ostringstream os;
  if (auto s = n.as_string()) os << '"' << s->get() << '"';
  else if (n.is_table()) os << "a table";
  else n.visit([&](auto&& v) { os << v; });
  return os.str();
}

const KeySpec* find_spec(const std::string& key) {
  for (const auto& k : schema())
    if (key == k.key) return &k;
  return nullptr;
}

[[noreturn]] void fail_range(const KeySpec& k, const std::string& value) {
  throw InputError(out_of_range_message(k.key, value, range_text(k)));
}

bool in_range(const KeySpec& k, double v) {
  if (!std::isfinite(v) && !(std::isinf(v) && std::isinf(k.hi) && v > 0)) return false;
  const bool lo_ok = k.lo_open ? v > k.lo : v >= k.lo;
  const bool hi_ok = std::isinf(k.hi) ? true : (k.hi_open ? v < k.hi : v <= k.hi);
  return lo_ok && hi_ok;
}

// Checks one leaf against its spec (type and range); returns nothing, throws on error.
void check_leaf(const KeySpec& k, const toml::node& n) {
  auto numeric = [&](double& out) {
    if (auto f = n.as_floating_point()) return out = f->get(), true;
    if (auto i = n.as_integer()) return out = double(i->get()), true;
    return false;
  };
  double v = 0;
  switch (k.kind) {
  case Kind::Real:
    if (!numeric(v)) throw InputError(std::string(k.key) + " = " + node_text(n) + " has the wrong type; expected a number in " + range_text(k));
    if (!in_range(k, v)) fail_range(k, node_text(n));
    return;
  case Kind::RealOrPeriodic:
    if (auto s = n.as_string()) {
      if (s->get() != "periodic") fail_range(k, node_text(n));
      return;
    }
    if (!numeric(v)) throw InputError(std::string(k.key) + " = " + node_text(n) + " has the wrong type; expected " + range_text(k));
    if (!in_range(k, v)) fail_range(k, node_text(n));
    return;
  case Kind::Integer: {
    auto i = n.as_integer();
    if (!i) throw InputError(std::string(k.key) + " = " + node_text(n) + " has the wrong type; expected an integer in " + range_text(k));
    if (!in_range(k, double(i->get()))) fail_range(k, node_text(n));
    return;
  }
  case Kind::Bool:
    if (!n.is_boolean()) throw InputError(std::string(k.key) + " = " + node_text(n) + " has the wrong type; expected true or false");
    return;
  case Kind::String: {
    auto s = n.as_string();
    if (!s) throw InputError(std::string(k.key) + " = " + node_text(n) + " has the wrong type; expected " + range_text(k));
    if (!k.choices.empty() && std::find(k.choices.begin(), k.choices.end(), s->get()) == k.choices.end())
      fail_range(k, node_text(n));
    return;
  }
  case Kind::StringList: {
    auto a = n.as_array();
    if (!a) throw InputError(std::string(k.key) + " = " + node_text(n) + " has the wrong type; expected " + range_text(k));
    for (const auto& e : *a) {
      auto s = e.as_string();
      if (!s || std::find(k.choices.begin(), k.choices.end(), s->get()) == k.choices.end())
        throw InputError(std::string(k.key) + " contains " + node_text(e) + ", which is not allowed; allowed: " + range_text(k));
    }
    return;
  }
  }
}

std::string known_keys_in(const std::string& section) {
  std::string out;
  for (const auto& k : schema()) {
    std::string key = k.key;
    if (key.rfind(section + ".", 0) == 0) out += (out.empty() ? "" : ", ") + key;
  }
  return out;
}

void check_table(const toml::table& t, const std::string& prefix) {
  for (const auto& [name, node] : t) {
    const std::string key = prefix.empty() ? std::string(name.str()) : prefix + "." + std::string(name.str());
    if (prefix.empty()) {
      if (!node.is_table()) {
        if (find_spec(key) == nullptr)
          throw InputError("unknown key '" + key + "' (top-level keys are tables: [geometry], [grain], [wall], [contact], [run], [output], [initial], [limits])");
      }
      const std::string known = known_keys_in(key);
      if (known.empty())
        throw InputError("unknown section [" + key + "]; allowed: [geometry], [grain], [wall], [contact], [run], [output], [initial], [limits]");
      if (!node.is_table()) throw InputError("'" + key + "' must be a table [" + key + "]");
      check_table(*node.as_table(), key);
      continue;
    }
    const KeySpec* spec = find_spec(key);
    if (!spec) {
      const std::string section = prefix;
      throw InputError("unknown key '" + key + "'; known keys in [" + section + "]: " + known_keys_in(section));
    }
    check_leaf(*spec, node);
  }
}

// Splits "a.b" into {"a","b"}; only two levels exist in the schema.
std::pair<std::string, std::string> split_key(const std::string& key) {
  const auto dot = key.find('.');
  if (dot == std::string::npos) return {key, ""};
  return {key.substr(0, dot), key.substr(dot + 1)};
}

void apply_override(toml::table& t, const std::string& assignment) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0)
    throw InputError("--set '" + assignment + "' must have the form key=value, e.g. geometry.angle_deg=30");
  std::string key = assignment.substr(0, eq), value = assignment.substr(eq + 1);
  auto trim = [](std::string s) {
    const auto b = s.find_first_not_of(" \t"), e = s.find_last_not_of(" \t");
    return b == std::string::npos ? std::string() : s.substr(b, e - b + 1);
  };
  key = trim(key);
  value = trim(value);
  if (!find_spec(key)) {
    const auto [sec, leaf] = split_key(key);
    const std::string known = known_keys_in(sec);
    throw InputError("--set: unknown key '" + key + "'" + (known.empty() ? std::string() : "; known keys in [" + sec + "]: " + known));
  }
  // The value is TOML (a number, true, "text", [..]); a bare word is taken as a string.
  toml::table parsed;
  try {
    parsed = toml::parse("v = " + value);
  } catch (const toml::parse_error&) {
    parsed = toml::table{{"v", value}};
  }
  const auto [sec, leaf] = split_key(key);
  if (!t.contains(sec)) t.insert(sec, toml::table{});
  auto* st = t[sec].as_table();
  if (!st) throw InputError("--set " + key + ": [" + sec + "] is not a table in the scene");
  st->insert_or_assign(leaf, *parsed.get("v"));
}

double get_real(const toml::table& t, const std::string& key) {
  const toml::node* n = t.at_path(key).node();
  if (!n) return std::numeric_limits<double>::quiet_NaN();
  if (auto f = n->as_floating_point()) return f->get();
  if (auto i = n->as_integer()) return double(i->get());
  return std::numeric_limits<double>::quiet_NaN();
}

std::optional<double> get_opt(const toml::table& t, const std::string& key) {
  if (!t.at_path(key).node()) return std::nullopt;
  return get_real(t, key);
}

// Inserts the defaults of every key the user did not set, so the recorded scene is complete.
void fill_defaults(toml::table& t) {
  for (const auto& k : schema()) {
    if (std::string(k.default_value).empty()) continue;
    if (t.at_path(k.key).node()) continue;
    const auto [sec, leaf] = split_key(k.key);
    if (!t.contains(sec)) t.insert(sec, toml::table{});
    auto parsed = toml::parse(std::string("v = ") + k.default_value);
    t[sec].as_table()->insert(leaf, *parsed.get("v"));
  }
}

} // namespace

bool Scene::wants(const std::string& d) const {
  return std::find(diagnostics.begin(), diagnostics.end(), d) != diagnostics.end();
}
double Scene::angle_deg() const noexcept { return rad_to_deg(angle); }
std::size_t Scene::grain_count() const noexcept {
  return static_cast<std::size_t>(std::llround(6.0 * holdup * length * width / kPi));
}

const std::string& default_scene_text() {
  static const std::string text = kDefaultSceneText;
  return text;
}

Scene parse_scene(const std::string& text, const std::string& origin,
                  const std::vector<std::string>& overrides) {
  toml::table t;
  try {
    t = toml::parse(text, origin);
  } catch (const toml::parse_error& e) {
    std::ostringstream os;
    os << origin << ":" << e.source().begin.line << ":" << e.source().begin.column
       << ": TOML syntax error: " << e.description();
    throw InputError(os.str());
  }
  for (const auto& o : overrides) apply_override(t, o);
  check_table(t, "");
  fill_defaults(t);

  Scene s;
  s.origin = origin;
  s.length = get_real(t, "geometry.length");
  if (auto w = t.at_path("geometry.width").as_string()) {
    s.periodic_y = true;
    s.width = get_real(t, "geometry.y_period");
    (void)w;
  } else {
    s.width = get_real(t, "geometry.width");
  }
  s.holdup = get_real(t, "geometry.holdup");
  s.angle = deg_to_rad(get_real(t, "geometry.angle_deg"));
  auto type_spec = [&](const std::string& sec) {
    ContactTypeSpec c;
    c.restitution = get_real(t, sec + ".restitution");
    c.tangential_restitution = get_real(t, sec + ".tangential_restitution");
    c.friction = get_real(t, sec + ".friction");
    c.kt_over_kn = get_opt(t, sec + ".kt_over_kn");
    c.gamma_n = get_opt(t, sec + ".gamma_n");
    c.gamma_t = get_opt(t, sec + ".gamma_t");
    return c;
  };
  s.grain = type_spec("grain");
  s.wall = type_spec("wall");
  s.stiffness = get_real(t, "contact.stiffness");
  s.wall_stiffness = get_opt(t, "contact.wall_stiffness");
  s.steps_per_collision = get_real(t, "contact.steps_per_collision");
  s.dt = get_opt(t, "contact.dt");
  s.skin = get_real(t, "contact.skin");
  s.near_skin = get_real(t, "contact.near_skin");
  s.calibrate_discrete = t.at_path("contact.calibrate_discrete").value_or(true);
  s.limit_damping = t.at_path("contact.limit_damping").value_or(true);
  s.force_loop = t.at_path("contact.force_loop").value_or<std::string>("auto");
  s.duration = get_real(t, "run.duration");
  s.seed = static_cast<std::uint64_t>(t.at_path("run.seed").value_or<int64_t>(1));
  s.mode = t.at_path("run.mode").value_or<std::string>("duration");
  s.max_duration = get_real(t, "run.max_duration");
  s.average_window = get_real(t, "run.average_window");
  s.checkpoint_interval = get_real(t, "run.checkpoint_interval");
  s.checkpoint_wall_seconds = get_real(t, "run.checkpoint_wall_seconds");
  s.steady_tolerance = get_real(t, "run.steady_tolerance");
  s.steady_window = get_real(t, "run.steady_window");
  s.threads = static_cast<int>(t.at_path("run.threads").value_or<int64_t>(0));
  s.series_interval = get_real(t, "output.series_interval");
  s.snapshot_interval = get_real(t, "output.snapshot_interval");
  s.sample_interval = get_real(t, "output.sample_interval");
  if (auto a = t.at_path("output.diagnostics").as_array())
    for (const auto& e : *a) s.diagnostics.push_back(e.value_or<std::string>(""));
  s.field_dy = get_real(t, "output.field_dy");
  s.field_dz = get_real(t, "output.field_dz");
  s.field_zmax = get_real(t, "output.field_zmax");
  s.cg_kernel = t.at_path("output.cg_kernel").value_or<std::string>("gaussian");
  s.cg_width = get_real(t, "output.cg_width");
  s.cg_cutoff = get_real(t, "output.cg_cutoff");
  s.lammps_data = t.at_path("initial.lammps_data").value_or<std::string>("");
  s.run_file = t.at_path("initial.run_file").value_or<std::string>("");
  s.initial_speed = get_real(t, "initial.speed");
  if (!s.run_file.empty() && !s.lammps_data.empty())
    throw InputError(s.origin + ": initial.run_file = \"" + s.run_file +
                     "\" and initial.lammps_data = \"" + s.lammps_data +
                     "\" both name an initial state; give one");
  s.max_overlap = get_real(t, "limits.max_overlap");
  s.max_speed = get_real(t, "limits.max_speed");

  // Cross-key rules: the neighbour search needs at least three cells across each periodic
  // direction (so a pair is seen through one image only), and a wall channel must hold a grain.
  if (s.near_skin > s.skin)
    throw InputError(out_of_range_message("contact.near_skin", std::to_string(s.near_skin),
                                          "[0, contact.skin = " + std::to_string(s.skin) + "]"));
  const double cell = 1.0 + s.skin;
  if (s.length < 3.0 * cell)
    throw InputError(out_of_range_message("geometry.length", std::to_string(s.length),
                                          ">= 3 (D + contact.skin) = " + std::to_string(3 * cell)));
  if (s.periodic_y && s.width < 3.0 * cell)
    throw InputError(out_of_range_message("geometry.y_period", std::to_string(s.width),
                                          ">= 3 (D + contact.skin) = " + std::to_string(3 * cell)));
  if (!s.periodic_y && s.width < 1.0)
    throw InputError(out_of_range_message("geometry.width", std::to_string(s.width), ">= 1 (one grain diameter)"));
  if (s.grain_count() < 1)
    throw InputError(out_of_range_message("geometry.holdup", std::to_string(s.holdup),
                                          "large enough for at least one grain (6 H L W / pi >= 0.5)"));
  if (s.grain_count() > 50'000'000)
    throw InputError(out_of_range_message("geometry.holdup", std::to_string(s.holdup),
                                          "at most 5e7 grains (6 H L W / pi)"));
  // The cross-section grid (diag_coarse_graining.cpp, make_grid): its cell count, worked out in
  // floating point so that a tiny spacing cannot overflow an integer, is capped. The key named
  // is the axis with more cells.
  {
    const double ny = std::max(1.0, std::round(s.width / s.field_dy));
    const double nz = std::max(1.0, std::ceil(s.field_zmax / s.field_dz - 1e-9));
    if (!(ny * nz <= kMaxFieldCells)) {
      const bool by_y = ny >= nz;
      std::ostringstream v, why;
      v << (by_y ? s.field_dy : s.field_dz) << " (output.field_" << (by_y ? "dz = " : "dy = ")
        << (by_y ? s.field_dz : s.field_dy) << ")";
      why << "a cross-section grid of at most " << kMaxFieldCells << " cells (width " << s.width
          << " / output.field_dy x output.field_zmax " << s.field_zmax
          << " / output.field_dz gives " << ny * nz << ")";
      throw InputError(
          out_of_range_message(by_y ? "output.field_dy" : "output.field_dz", v.str(), why.str()));
    }
  }
  if (s.mode == "until_steady" && s.max_duration < s.average_window)
    throw InputError(out_of_range_message("run.max_duration", std::to_string(s.max_duration),
                                          ">= run.average_window = " + std::to_string(s.average_window)));

  std::ostringstream os;
  os << t;
  s.toml_text = os.str();
  return s;
}

Scene load_scene_file(const std::string& path, const std::vector<std::string>& overrides) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError("cannot open scene file '" + path + "'");
  std::ostringstream os;
  os << in.rdbuf();
  return parse_scene(os.str(), path, overrides);
}

Scene default_scene(const std::vector<std::string>& overrides) {
  return parse_scene(default_scene_text(), "<embedded default>", overrides);
}

std::vector<SceneKeyDoc> scene_key_docs() {
  std::vector<SceneKeyDoc> out;
  for (const auto& k : schema()) {
    const char* type = k.kind == Kind::Real ? "number" : k.kind == Kind::Integer ? "integer"
                     : k.kind == Kind::Bool ? "bool" : k.kind == Kind::String ? "string"
                     : k.kind == Kind::StringList ? "list of strings" : "number or \"periodic\"";
    out.push_back({k.key, type, *k.default_value ? k.default_value : "(unset)", range_text(k), k.doc});
  }
  return out;
}

} // namespace chute::dem
