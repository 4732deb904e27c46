// Grid parsing, expansion and validation (`chute sweep`). Validation reuses the scene parser:
// each combination becomes the base scene plus `key=value` overrides, exactly what
// `chute dem run --set` applies, so a refused value reads the same in both places.
#include "chute/sweep/grid.hpp"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <tuple>

#ifndef TOML_ASSERT
#define TOML_ASSERT(expr) static_cast<void>(0) // see dem/src/scene.cpp
#endif
#include <toml++/toml.h>

#include "chute/common/error.hpp"
#include "chute/dem/lammps_bridge.hpp"

namespace chute::sweep {
namespace fs = std::filesystem;
namespace {

constexpr std::size_t kMaxCombinations = 100000;

std::string read_text_file(const std::string& path, const std::string& what) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError("cannot open " + what + " '" + path + "'");
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

std::string toml_of(const toml::node& n) {
  toml::table t;
  t.insert("v", n);
  std::ostringstream os;
  os << t;
  std::string s = os.str(); // "v = ..."
  const auto eq = s.find('=');
  s = s.substr(eq + 1);
  const auto b = s.find_first_not_of(" \t"), e = s.find_last_not_of(" \t\r\n");
  return s.substr(b, e - b + 1);
}

std::string number_text(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

VaryValue value_of(const toml::node& n) {
  VaryValue v;
  v.toml = toml_of(n);
  if (auto s = n.as_string()) {
    v.text = s->get();
  } else if (auto i = n.as_integer()) {
    v.numeric = true;
    v.number = double(i->get());
    v.text = std::to_string(i->get());
  } else if (auto f = n.as_floating_point()) {
    v.numeric = true;
    v.number = f->get();
    v.text = number_text(f->get());
  } else if (auto b = n.as_boolean()) {
    v.numeric = true;
    v.number = b->get() ? 1.0 : 0.0;
    v.text = b->get() ? "true" : "false";
  } else if (auto a = n.as_array()) {
    std::string t = "[";
    for (std::size_t i = 0; i < a->size(); ++i) {
      const toml::node& e = *a->get(i);
      t += (i ? "," : "") + (e.is_string() ? std::string(e.as_string()->get()) : toml_of(e));
    }
    v.text = t + "]";
  } else {
    v.text = v.toml;
  }
  return v;
}

bool same_value(const toml::node& a, const toml::node& b) {
  const bool an = a.is_integer() || a.is_floating_point();
  const bool bn = b.is_integer() || b.is_floating_point();
  if (an && bn) {
    auto num = [](const toml::node& n) {
      return n.is_integer() ? double(n.as_integer()->get()) : n.as_floating_point()->get();
    };
    return num(a) == num(b);
  }
  return a.type() == b.type() && toml_of(a) == toml_of(b);
}

struct Leaf {
  std::string key;
  const toml::node* node;
  std::tuple<std::uint32_t, std::uint32_t> where;
};

// Flattens [vary] (quoted dotted keys, or nested tables [vary.geometry]) into leaves.
void collect_leaves(const toml::table& t, const std::string& prefix, std::vector<Leaf>& out) {
  for (const auto& [k, node] : t) {
    const std::string key =
        prefix.empty() ? std::string(k.str()) : prefix + "." + std::string(k.str());
    if (auto sub = node.as_table()) {
      collect_leaves(*sub, key, out);
      continue;
    }
    out.push_back({key, &node, {k.source().begin.line, k.source().begin.column}});
  }
}

std::string sanitize(const std::string& s) {
  std::string out;
  for (unsigned char c : s) {
    const bool ok = std::isalnum(c) || c == '.' || c == '+' || c == '-';
    out += ok ? static_cast<char>(c) : '_';
  }
  if (out.size() > 24) out.resize(24);
  return out;
}

std::string grid_label(const Grid& g) {
  return g.path.empty() ? std::string("<grid>") : g.path;
}

} // namespace

std::size_t Grid::size() const noexcept {
  std::size_t n = 1;
  for (const auto& a : axes) n *= a.values.size();
  return n;
}

Grid parse_grid(const std::string& text, const std::string& path, bool load_base) {
  Grid g;
  g.path = path;
  g.text = text;
  const std::string label = path.empty() ? std::string("<grid>") : path;
  toml::table t;
  try {
    t = toml::parse(text, label);
  } catch (const toml::parse_error& e) {
    std::ostringstream os;
    os << label << ":" << e.source().begin.line << ":" << e.source().begin.column
       << ": TOML syntax error: " << e.description();
    throw InputError(os.str());
  }
  for (const auto& [k, node] : t) {
    const std::string key(k.str());
    if (key != "base" && key != "name" && key != "vary" && key != "stiffen" && key != "engine" &&
        key != "lammps")
      throw InputError(label + ": unknown grid key '" + key +
                       "'; allowed: base (a scene file or a [base] table), name, engine, [vary], "
                       "[stiffen], [lammps]");
  }

  // engine and [lammps]: who steps the points (docs/cluster.md)
  if (const toml::node* n = t.get("engine")) {
    auto s = n->as_string();
    if (!s || (s->get() != "chute" && s->get() != "lammps"))
      throw InputError(label + ": engine = " + toml_of(*n) + "; allowed: \"chute\", \"lammps\"");
    g.engine = s->get();
  }
  if (const toml::node* n = t.get("lammps")) {
    const toml::table* lt = n->as_table();
    if (!lt) throw InputError(label + ": lammps must be a table [lammps]");
    for (const auto& [k, node] : *lt) {
      const std::string key(k.str());
      if (key == "ranks") {
        const auto v = node.value<std::int64_t>();
        if (!node.is_integer() || !v || *v < 1 || *v > 100000)
          throw InputError(label + ": [lammps] ranks = " + toml_of(node) +
                           "; allowed: an integer in [1, 100000]");
        g.lammps_ranks = static_cast<int>(*v);
      } else if (key == "lmp" || key == "mpirun") {
        auto s = node.as_string();
        if (!s || s->get().empty())
          throw InputError(label + ": [lammps] " + key + " = " + toml_of(node) +
                           "; allowed: a program name or path");
        (key == "lmp" ? g.lammps_lmp : g.lammps_mpirun) = s->get();
      } else if (key == "accept") {
        auto a = node.as_array();
        if (!a) throw InputError(label + ": [lammps] accept must be a list of difference names");
        for (const auto& e : *a) {
          auto s = e.as_string();
          if (!s)
            throw InputError(label + ": [lammps] accept holds " + toml_of(e) +
                             "; allowed: names such as \"wall_limit_damping\"");
          g.lammps_accept.push_back(s->get());
        }
      } else {
        throw InputError(label + ": unknown key '" + key +
                         "' in [lammps]; allowed: ranks, lmp, mpirun, accept");
      }
    }
  }
  const fs::path grid_dir =
      path.empty() ? fs::current_path() : fs::absolute(fs::path(path)).parent_path();

  // name
  if (const toml::node* n = t.get("name")) {
    auto s = n->as_string();
    if (!s || s->get().empty())
      throw InputError(label + ": name = " + toml_of(*n) + " must be a non-empty string");
    g.name = s->get();
  } else {
    g.name = path.empty() ? std::string("sweep") : fs::path(path).stem().string();
  }

  // base: a file (relative to the grid), an inline table, or absent (the embedded default).
  g.base_dir = grid_dir.string();
  if (const toml::node* n = t.get("base")) {
    if (auto s = n->as_string()) {
      if (s->get().empty()) throw InputError(label + ": base = \"\" names no scene file");
      const fs::path p =
          fs::path(s->get()).is_absolute() ? fs::path(s->get()) : grid_dir / fs::path(s->get());
      g.base_origin = s->get();
      g.base_dir = p.parent_path().string();
      if (load_base)
        g.base_text = read_text_file(p.string(), "base scene file (base = \"" + s->get() +
                                                     "\" in " + label + ")");
    } else if (auto bt = n->as_table()) {
      std::ostringstream os;
      os << *bt;
      g.base_text = os.str();
      g.base_origin = label + " [base]";
    } else {
      throw InputError(label + ": base = " + toml_of(*n) +
                       " must be a scene file name (string) or a [base] table");
    }
  } else {
    g.base_text = dem::default_scene_text();
    g.base_origin = "<embedded default>";
  }

  // stiffen
  if (const toml::node* sn = t.get("stiffen")) {
    const toml::table* st = sn->as_table();
    if (!st) throw InputError(label + ": stiffen must be a table [stiffen] with ladder = [...]");
    for (const auto& [k, node] : *st)
      if (k.str() != "ladder")
        throw InputError(label + ": unknown key '" + std::string(k.str()) +
                         "' in [stiffen]; allowed: ladder (increasing contact.stiffness values)");
    const toml::array* a = st->get_as<toml::array>("ladder");
    if (!a || a->empty())
      throw InputError(label + ": [stiffen] needs ladder = [k_n, ...], a non-empty list of "
                               "increasing contact.stiffness values");
    for (std::size_t i = 0; i < a->size(); ++i) {
      const toml::node& e = *a->get(i);
      const std::optional<double> v = e.value<double>();
      if (!v || !(*v > 0) || !(*v <= 1e10))
        throw InputError(label + ": [stiffen] ladder value " + std::to_string(i + 1) + " = " +
                         toml_of(e) + " must be a number in (0, 1e10] (contact.stiffness)");
      if (!g.stiffen_ladder.empty() && !(*v > g.stiffen_ladder.back()))
        throw InputError(label + ": [stiffen] ladder must increase; value " +
                         std::to_string(i + 1) + " = " + toml_of(e) + " follows " +
                         number_text(g.stiffen_ladder.back()));
      g.stiffen_ladder.push_back(*v);
    }
  }

  // vary
  const toml::node* vn = t.get("vary");
  if (!vn)
    throw InputError(label + ": no [vary] table; give at least one scene key with a list "
                             "of values, e.g. \"geometry.holdup\" = [4, 6, 8]");
  const toml::table* vt = vn->as_table();
  if (!vt) throw InputError(label + ": vary must be a table [vary]");
  std::vector<Leaf> leaves;
  collect_leaves(*vt, "", leaves);
  if (leaves.empty())
    throw InputError(label +
                     ": [vary] is empty; give at least one scene key with a list of values");
  std::stable_sort(leaves.begin(), leaves.end(),
                   [](const Leaf& a, const Leaf& b) { return a.where < b.where; });
  std::set<std::string> known;
  for (const auto& d : dem::scene_key_docs()) known.insert(d.key);
  known.insert("engine"); // not a scene key: which engine steps the point
  for (const Leaf& l : leaves) {
    if (!known.count(l.key)) {
      std::string in_section;
      const auto dot = l.key.find('.');
      const std::string sec = dot == std::string::npos ? l.key : l.key.substr(0, dot);
      for (const auto& k : known)
        if (k.rfind(sec + ".", 0) == 0) in_section += (in_section.empty() ? "" : ", ") + k;
      throw InputError(label + ": [vary] key '" + l.key + "' is not a scene key" +
                       (in_section.empty() ? std::string(" (see chute dem keys)")
                                           : "; known keys in [" + sec + "]: " + in_section));
    }
    const toml::array* a = l.node->as_array();
    if (!a)
      throw InputError(label + ": [vary] \"" + l.key + "\" = " + toml_of(*l.node) +
                       " must be a list of values, e.g. [" + toml_of(*l.node) + "]");
    if (a->empty()) throw InputError(label + ": [vary] \"" + l.key + "\" is an empty list");
    VaryAxis axis{l.key, {}};
    for (std::size_t i = 0; i < a->size(); ++i) {
      const toml::node& e = *a->get(i);
      if (e.is_table())
        throw InputError(label + ": [vary] \"" + l.key + "\" value " + std::to_string(i + 1) +
                         " is a table; values are numbers, strings, booleans or lists");
      for (std::size_t j = 0; j < i; ++j)
        if (same_value(e, *a->get(j)))
          throw InputError(label + ": [vary] \"" + l.key + "\" lists " + toml_of(e) +
                           " twice (values " + std::to_string(j + 1) + " and " +
                           std::to_string(i + 1) + ")");
      if (l.key == "engine" &&
          !(e.is_string() && (e.as_string()->get() == "chute" || e.as_string()->get() == "lammps")))
        throw InputError(label + ": [vary] \"engine\" value " + std::to_string(i + 1) + " = " +
                         toml_of(e) + "; allowed: \"chute\", \"lammps\"");
      axis.values.push_back(value_of(e));
    }
    g.axes.push_back(std::move(axis));
  }
  std::size_t n = 1;
  for (const auto& ax : g.axes) {
    n *= ax.values.size();
    if (n > kMaxCombinations)
      throw InputError(label + ": the grid has more than " + std::to_string(kMaxCombinations) +
                       " combinations; split it into several sweeps");
  }

  // Keys set in the base and varied: the vary values win (documented; reported as a note).
  if (!g.base_text.empty()) {
    try {
      const toml::table bt = toml::parse(g.base_text, g.base_origin);
      for (const auto& ax : g.axes)
        if (bt.at_path(ax.key).node()) g.overridden.push_back(ax.key);
    } catch (const toml::parse_error&) {
      // reported with its line by the scene parser in expand()
    }
  }
  return g;
}

Grid load_grid_file(const std::string& path, bool load_base) {
  return parse_grid(read_text_file(path, "grid file"), path, load_base);
}

std::vector<Combination> combinations(const Grid& g) {
  const std::size_t n = g.size();
  // Short labels: the key's leaf (holdup), or section_leaf when two axes share a leaf.
  std::vector<std::string> labels;
  std::map<std::string, int> leaf_count;
  for (const auto& a : g.axes) ++leaf_count[a.key.substr(a.key.rfind('.') + 1)];
  for (const auto& a : g.axes) {
    const std::string leaf = a.key.substr(a.key.rfind('.') + 1);
    std::string lab = leaf_count[leaf] > 1 ? a.key : leaf;
    std::replace(lab.begin(), lab.end(), '.', '_');
    labels.push_back(lab);
  }
  const int width = n > 10000 ? int(std::to_string(n - 1).size()) : 4;
  std::vector<Combination> out;
  out.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    Combination c;
    c.index = i;
    c.choice.assign(g.axes.size(), 0);
    std::size_t rest = i;
    for (std::size_t k = g.axes.size(); k-- > 0;) { // last axis fastest
      c.choice[k] = rest % g.axes[k].values.size();
      rest /= g.axes[k].values.size();
    }
    char buf[32];
    std::snprintf(buf, sizeof buf, "r%0*zu", width, i);
    c.id = buf;
    for (std::size_t k = 0; k < g.axes.size(); ++k)
      c.id += "_" + labels[k] + "-" + sanitize(g.axes[k].values[c.choice[k]].text);
    out.push_back(std::move(c));
  }
  return out;
}

std::string engine_of(const Grid& g, const Combination& c) {
  for (std::size_t k = 0; k < g.axes.size(); ++k)
    if (g.axes[k].key == "engine") return g.axes[k].values[c.choice[k]].text;
  return g.engine;
}

std::vector<std::string> overrides_of(const Grid& g, const Combination& c) {
  std::vector<std::string> sets;
  for (std::size_t k = 0; k < g.axes.size(); ++k)
    if (g.axes[k].key != "engine")
      sets.push_back(g.axes[k].key + "=" + g.axes[k].values[c.choice[k]].toml);
  return sets;
}

std::string describe(const Grid& g, const Combination& c) {
  std::string s;
  for (std::size_t k = 0; k < g.axes.size(); ++k)
    s += (k ? ", " : "") + g.axes[k].key + " = " + g.axes[k].values[c.choice[k]].toml;
  return s;
}

std::vector<ExpandedRun> expand(const Grid& g) {
  const std::vector<Combination> combos = combinations(g);
  std::vector<ExpandedRun> out;
  out.reserve(combos.size());
  std::size_t bad = 0;
  std::string first_error;
  const std::string label = grid_label(g);
  const std::string grid_file = g.path.empty() ? "<grid>" : fs::path(g.path).filename().string();
  for (const Combination& c : combos) {
    try {
      std::vector<std::string> sets = overrides_of(g, c);
      dem::Scene s = dem::parse_scene(g.base_text, g.base_origin, sets);
      // The run's scene lives in another directory: a relative LAMMPS data file is made absolute
      // (relative to the base scene's directory, where it was written).
      // So is a relative initial.run_file.
      bool moved = false;
      for (const auto& [key, value] :
           {std::pair<std::string, std::string>{"initial.lammps_data", s.lammps_data},
            {"initial.run_file", s.run_file}})
        if (!value.empty() && fs::path(value).is_relative()) {
          toml::table tmp;
          tmp.insert("v", (fs::path(g.base_dir) / value).lexically_normal().string());
          std::ostringstream os;
          os << tmp;
          sets.push_back(key + "=" + os.str().substr(os.str().find('=') + 1));
          moved = true;
        }
      if (moved) s = dem::parse_scene(g.base_text, g.base_origin, sets);
      if (engine_of(g, c) == "lammps") {
        // What LAMMPS cannot run is refused now, not when the point's turn comes.
        if (!g.stiffen_ladder.empty())
          throw InputError("[stiffen] goes on from chute's contact springs, which a LAMMPS "
                           "point has not; allowed with engine \"lammps\": no [stiffen]");
        for (const auto& d : dem::lammps_differences(s))
          if (!d.acceptable || std::find(g.lammps_accept.begin(), g.lammps_accept.end(), d.name) ==
                                   g.lammps_accept.end())
            throw InputError("engine \"lammps\": " + d.key + ": " + d.message +
                             (d.acceptable
                                  ? " (accept it with [lammps] accept = [\"" + d.name + "\"])"
                                  : std::string()));
      }
      std::ostringstream os;
      os << "# chute sweep \"" << g.name << "\": run " << c.id << " (" << c.index + 1 << " of "
         << combos.size() << ") of grid " << grid_file << ", base " << g.base_origin << "\n";
      for (std::size_t k = 0; k < g.axes.size(); ++k)
        os << "#   " << g.axes[k].key << " = " << g.axes[k].values[c.choice[k]].toml << "\n";
      if (engine_of(g, c) == "lammps")
        os << "#   engine = \"lammps\" (chute dem run-lammps, " << g.lammps_ranks << " rank"
           << (g.lammps_ranks > 1 ? "s" : "") << ")\n";
      os << "# Written by chute sweep: edit the grid, not this file.\n\n" << s.toml_text;
      out.push_back({c, std::move(s), os.str()});
    } catch (const InputError& e) {
      if (bad == 0)
        first_error = label + ": run " + c.id + " (" + describe(g, c) + "): " + e.what();
      ++bad;
    }
  }
  if (bad == 0) return out;
  if (bad > 1)
    first_error += " (" + std::to_string(bad) + " of " + std::to_string(combos.size()) +
                   " combinations are invalid)";
  throw InputError(first_error + "; nothing was run");
}

} // namespace chute::sweep
