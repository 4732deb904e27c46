// `chute dem import-lammps` (chute/dem/lammps_bridge.hpp): LAMMPS's dumps of an exported scene
// replayed through chute's run driver. The dump is read one frame at a time (a run of 1e6
// grains and thousands of frames never sits in memory), each problem an InputError naming the
// file and the line.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <optional>
#include <sstream>
#ifndef TOML_ASSERT
#define TOML_ASSERT(expr) static_cast<void>(0)
#endif
#include <toml++/toml.h>

#include "chute/common/error.hpp"
#include "chute/dem/contact/coefficients.hpp"
#include "chute/dem/lammps_bridge.hpp"
#include "lammps_bridge_internal.hpp"

namespace chute::dem {

namespace fs = std::filesystem;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string read_all(const fs::path& p, const char* what) {
  std::ifstream in(p, std::ios::binary);
  if (!in)
    throw InputError(
        "import-lammps: no " + std::string(what) + " '" + p.string() + "'" +
        (std::string(what) == "LAMMPS output"
             ? " (has LAMMPS run in this folder? lmp -in " + std::string(lammps::kInput) + ")"
             : std::string()));
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

/// The pair contacts, the largest overlap and the normal springs' energy k_n delta^2/2
/// (normal_spring_dashpot.hpp) of a frame, as chute's force loop counts them (pairs closer than
/// r_i + r_j, walls closer than r): a cell list over the dumped positions.
void count_contacts(const Particles& p, const Scene& s, const DerivedContacts& k, StepTally& t) {
  const std::size_t n = p.size();
  double rmax = 0, zmax = 0;
  for (std::size_t i = 0; i < n; ++i)
    rmax = std::max(rmax, p.r[i]), zmax = std::max(zmax, p.x[i].z);
  const double cell = std::max(2.0 * rmax, 1e-9);
  const double L = s.length, W = s.width;
  const int nx = std::max(1, static_cast<int>(L / cell));
  const int ny = std::max(1, static_cast<int>(W / cell));
  const int nz = std::max(1, static_cast<int>(zmax / cell) + 1);
  auto wrap = [](double v, double period) { return v - period * std::floor(v / period); };
  std::vector<std::vector<std::uint32_t>> cells(static_cast<std::size_t>(nx) * ny * nz);
  auto index = [&](int a, int b, int c) { return (static_cast<std::size_t>(c) * ny + b) * nx + a; };
  std::vector<std::array<int, 3>> where(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double x = wrap(p.x[i].x, L), y = s.periodic_y ? wrap(p.x[i].y, W) : p.x[i].y;
    const int a = std::clamp(static_cast<int>(x / L * nx), 0, nx - 1);
    const int b = std::clamp(static_cast<int>(y / W * ny), 0, ny - 1);
    const int c = std::clamp(static_cast<int>(p.x[i].z / cell), 0, nz - 1);
    where[i] = {a, b, c};
    cells[index(a, b, c)].push_back(static_cast<std::uint32_t>(i));
  }
  std::size_t pairs = 0;
  double worst = t.max_overlap, elastic = 0;
  auto wall = [&](double delta) {
    if (delta > 0) elastic += 0.5 * k.wall.kn * delta * delta;
    worst = std::max(worst, delta);
  };
  std::vector<std::size_t> seen; // neighbour cells once each (few cells across a period)
  for (std::size_t i = 0; i < n; ++i) {
    seen.clear();
    for (int dc = -1; dc <= 1; ++dc) {
      const int c = where[i][2] + dc;
      if (c < 0 || c >= nz) continue;
      for (int db = -1; db <= 1; ++db) {
        int b = where[i][1] + db;
        if (s.periodic_y)
          b = (b + ny) % ny;
        else if (b < 0 || b >= ny)
          continue;
        for (int da = -1; da <= 1; ++da) {
          const int a = (where[i][0] + da + nx) % nx;
          const std::size_t id = index(a, b, c);
          if (std::find(seen.begin(), seen.end(), id) != seen.end()) continue;
          seen.push_back(id);
          for (std::uint32_t j : cells[id]) {
            if (j <= i) continue;
            Vec3 d = p.x[j] - p.x[i];
            d.x -= L * std::round(d.x / L);
            if (s.periodic_y) d.y -= W * std::round(d.y / W);
            const double rs = p.r[i] + p.r[j];
            const double d2 = d.x * d.x + d.y * d.y + d.z * d.z;
            if (d2 < rs * rs) {
              ++pairs;
              const double delta = rs - std::sqrt(d2);
              elastic += 0.5 * k.grain.kn * delta * delta;
              worst = std::max(worst, delta);
            }
          }
        }
      }
    }
    wall(p.r[i] - p.x[i].z);
    if (!s.periodic_y) wall(p.r[i] - p.x[i].y), wall(p.r[i] - (W - p.x[i].y));
  }
  t.pair_contacts = pairs;
  t.max_overlap = worst;
  t.elastic_energy += elastic;
}

/// A LAMMPS text dump (custom or local), read line by line, each problem naming file and line.
class DumpText {
public:
  explicit DumpText(fs::path path) : path_(std::move(path)), in_(path_) {
    if (!in_)
      throw InputError("import-lammps: no LAMMPS output '" + path_.string() +
                       "' (has LAMMPS run in this folder? lmp -in " + lammps::kInput + ")");
  }
  [[noreturn]] void fail(const std::string& what) const {
    throw InputError("LAMMPS dump " + path_.string() + ", line " + std::to_string(line_) + ": " +
                     what);
  }
  bool getline(std::string& s) {
    if (!std::getline(in_, s)) return false;
    ++line_;
    return true;
  }
  const std::string& need() {
    if (!getline(buf_)) fail("ends inside a frame (was LAMMPS stopped while writing?)");
    return buf_;
  }
  void expect(const std::string& line, const char* what) {
    if (line != what) fail(std::string("expected '") + what + "', read '" + line + "'");
  }
  long long integer(const std::string& s, const char* what) {
    std::size_t used = 0;
    long long v = 0;
    try {
      v = std::stoll(s, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0) fail(std::string(what) + " '" + s + "' is not an integer");
    return v;
  }
  /// The header of the next frame: its step and row count, the column names. False at the end.
  bool header(const char* count_item, const char* rows_item, std::uint64_t& step, long long& rows) {
    std::string line;
    if (!getline(line)) return false;
    expect(line, "ITEM: TIMESTEP");
    step = static_cast<std::uint64_t>(integer(need(), "timestep"));
    expect(need(), count_item);
    rows = integer(need(), "number of rows");
    if (rows < 0) fail("a negative number of rows");
    const std::string bounds = need();
    if (bounds.rfind("ITEM: BOX BOUNDS", 0) != 0)
      fail("expected ITEM: BOX BOUNDS, read '" + bounds + "'");
    for (int k = 0; k < 3; ++k) need();
    const std::string cols = need();
    if (cols.rfind(rows_item, 0) != 0)
      fail(std::string("expected ") + rows_item + ", read '" + cols + "'");
    if (cols != header_) {
      header_ = cols;
      names.clear();
      col.clear();
      std::istringstream is(cols.substr(std::string(rows_item).size()));
      for (std::string w; is >> w;) col[w] = names.size(), names.push_back(w);
    }
    return true;
  }
  /// One row of numbers into v (one per column).
  void row(std::vector<double>& v) {
    const std::string& r = need();
    const char* c = r.c_str();
    v.resize(names.size());
    for (std::size_t q = 0; q < v.size(); ++q) {
      char* end = nullptr;
      v[q] = std::strtod(c, &end);
      if (end == c) fail("column " + std::to_string(q + 1) + " (" + names[q] + ") is not a number");
      c = end;
    }
  }
  std::size_t column(const std::string& name, const std::string& why) const {
    const auto it = col.find(name);
    if (it == col.end()) fail("column '" + name + "' missing (" + why + ")");
    return it->second;
  }
  std::vector<std::string> names;
  std::map<std::string, std::size_t> col;

private:
  fs::path path_;
  std::ifstream in_;
  std::size_t line_ = 0;
  std::string buf_, header_;
};

/// grains.dump (and pairs.dump, for the contact stress), one frame at a time.
class DumpReplay final : public ReplaySource {
public:
  DumpReplay(fs::path dump, fs::path pairs, const Scene& scene,
             std::vector<std::pair<std::string, std::string>> prov, std::string engine,
             double wall_seconds, std::int64_t id_offset)
      : grains_(std::move(dump)), scene_(scene), k_(derive_contacts(scene)),
        prov_(std::move(prov)), engine_(std::move(engine)), wall_(wall_seconds),
        id_offset_(id_offset) {
    if (!pairs.empty()) pairs_.emplace(std::move(pairs));
    prov_.emplace_back("elastic_energy_includes", elastic_energy_includes());
  }

  // A tangential spring is known from a dumped force only where the force is the spring's
  // alone: F_t = -k_t xi - m_eff gamma_t v_t with gamma_t = 0 (the dashpot's v_t is not dumped).
  // Walls: fix wall/gran dumps the force the step applied, after the Coulomb reset of the spring
  // (tangential_spring_coulomb.hpp: -k_t xi = F_t then too), so every wall spring is known.
  // Pairs: compute pair/local re-evaluates the force from the stored spring with the
  // end-of-step velocities and caps it at mu |F_n| without resetting the spring: below the cap
  // the dumped F_t is -k_t xi, at the cap only a lower bound of it.
  bool wall_springs_known() const { return k_.wall.gamma_t == 0.0 && k_.wall.kt > 0.0; }
  bool pair_springs_known() const {
    return pairs_.has_value() && k_.grain.gamma_t == 0.0 && k_.grain.kt > 0.0;
  }
  std::string elastic_energy_includes() const override {
    std::string s = "the normal springs k_n delta^2/2 of every pair and wall contact (delta from the "
                    "dumped positions); ";
    s += wall_springs_known()
             ? "the tangential springs of every wall contact, |F_t|^2/(2 k_t) of fix wall/gran's "
               "applied force (gamma_t = 0: F_t = -k_t xi); "
             : "not the wall contacts' tangential springs (wall gamma_t != 0: the force is not the "
               "spring's alone); ";
    s += pair_springs_known()
             ? "the tangential springs of the pair contacts, |F_t|^2/(2 k_t) of compute "
               "pair/local's force: exact below the Coulomb cap; at the cap (pair/local caps the "
               "force with the end-of-step velocities, not the spring) the lower bound "
               "(mu |F_n|)^2/(2 k_t), the step having capped the spring at mu |F_n| with the "
               "half-step ones"
             : pairs_ ? "not the pair contacts' tangential springs (grain gamma_t != 0: the "
                        "force is not the spring's alone)"
                      : "not the pair contacts' tangential springs (no pairs.dump: the scene has "
                        "no \"fields\")";
    return s + ". Per row, /observables/elastic_energy_inexact_contacts counts the contacts whose "
               "tangential spring is at the bound or left out, elastic_energy_inexact_part is "
               "their part of the number.";
  }

  bool next(ReplayFrame& f) override {
    long long n = 0;
    DumpText& g = grains_;
    if (!g.header("ITEM: NUMBER OF ATOMS", "ITEM: ATOMS", f.step, n)) return false;
    if (n <= 0) g.fail("a frame without grains");
    columns();
    f.grains = Particles{};
    f.tally = StepTally{};
    f.tally.elastic_energy = 0; // what the dumps hold of it (elastic_energy_includes)
    f.records.clear();
    f.has_records = pairs_.has_value();
    std::vector<double> v;
    Particles& p = f.grains;
    std::vector<std::pair<std::size_t, std::size_t>> at_wall; // grain, wall
    for (long long a = 0; a < n; ++a) {
      g.row(v);
      p.add(static_cast<std::int64_t>(v[c_[0]]) - id_offset_, {v[c_[3]], v[c_[4]], v[c_[5]]},
            v[c_[1]], v[c_[2]], {v[c_[6]], v[c_[7]], v[c_[8]]});
      p.w.back() = {v[c_[9]], v[c_[10]], v[c_[11]]};
      p.img_x.back() = static_cast<std::int32_t>(v[c_[12]]);
      p.img_y.back() = static_cast<std::int32_t>(v[c_[13]]);
      if (a > 0 && p.id[p.size() - 2] >= p.id.back())
        g.fail("atoms not sorted by id (dump_modify sort id)");
      for (std::size_t w = 0; w < walls_.size(); ++w) {
        const auto& q = walls_[w];
        if (v[q[0]] == 0.0) continue;
        const Vec3 on_grain{v[q[1]], v[q[2]], v[q[3]]};
        ++f.tally.wall_contacts;
        if (wall_springs_known()) {
          // The normal is z at the base, y at a side wall: F_t is the force's other two parts.
          const double ft2 = w == 0 ? on_grain.x * on_grain.x + on_grain.y * on_grain.y
                                    : on_grain.x * on_grain.x + on_grain.z * on_grain.z;
          f.tally.elastic_energy += ft2 / (2.0 * k_.wall.kt);
        } else {
          ++f.tally.springs_inexact;
        }
        f.tally.wall_force[w] -= on_grain; // on the wall: the reaction
        if (f.has_records)
          f.records.push_back({static_cast<std::uint32_t>(p.size() - 1),
                               -1 - static_cast<std::int32_t>(w),
                               p.x.back(),
                               {v[q[4]], v[q[5]], v[q[6]]},
                               on_grain});
      }
    }
    count_contacts(p, scene_, k_, f.tally);
    if (pairs_) read_pairs(f);
    if (!pair_springs_known()) f.tally.springs_inexact += f.tally.pair_contacts;
    return true;
  }
  std::vector<std::pair<std::string, std::string>> provenance() const override { return prov_; }
  std::string engine() const override { return engine_; }
  double wall_seconds() const override { return wall_; }

private:
  void columns() {
    DumpText& g = grains_;
    const char* need[] = {"id", "radius", "mass",   "x",      "y",      "z",  "vx",
                          "vy", "vz",     "omegax", "omegay", "omegaz", "ix", "iy"};
    for (int k = 0; k < 14; ++k)
      c_[k] = g.column(need[k], std::string("the dump of ") + lammps::kInput + " has it");
    walls_.clear();
    for (const char* w : {"base", "wall_lo", "wall_hi"}) {
      if (scene_.periodic_y && std::string(w) != "base") continue;
      std::array<std::size_t, 7> q{};
      for (int k = 0; k < (pairs_ ? 7 : 4); ++k)
        q[k] = g.column("f_" + std::string(w) + "[" + std::to_string(k + 1) + "]",
                        std::string("the contacts of wall ") + w);
      walls_.push_back(q);
    }
  }

  // The pairs of the same step: records with the force on the first grain and the second
  // grain's image nearest the first (the branch vector chute's stress uses).
  void read_pairs(ReplayFrame& f) {
    DumpText& d = *pairs_;
    std::uint64_t step = 0;
    long long n = 0;
    if (!d.header("ITEM: NUMBER OF ENTRIES", "ITEM: ENTRIES", step, n))
      d.fail("ends before step " + std::to_string(f.step) + " of " + lammps::kDump);
    if (step != f.step)
      d.fail("step " + std::to_string(step) + " where " + lammps::kDump + " has step " +
             std::to_string(f.step));
    if (n == 0) return; // LAMMPS writes no column names for an empty frame
    std::size_t q[8];
    const char* names[] = {"c_contact_ids[1]",    "c_contact_ids[2]",    "c_contact_forces[1]",
                           "c_contact_forces[2]", "c_contact_forces[3]", "c_contact_forces[4]",
                           "c_contact_forces[5]", "c_contact_forces[6]"};
    for (int k = 0; k < 8; ++k)
      q[k] = d.column(names[k], std::string("the contacts of ") + lammps::kInput);
    const Particles& p = f.grains;
    const std::int64_t first = p.id.front();
    auto row_of = [&](double id) {
      const std::int64_t k = static_cast<std::int64_t>(id) - id_offset_ - first;
      if (k < 0 || k >= static_cast<std::int64_t>(p.size()) ||
          p.id[static_cast<std::size_t>(k)] != k + first)
        d.fail("atom id " + std::to_string(static_cast<long long>(id)) +
               " is not a grain of the step");
      return static_cast<std::size_t>(k);
    };
    std::vector<double> v;
    const double L = scene_.length, W = scene_.width;
    for (long long e = 0; e < n; ++e) {
      d.row(v);
      const std::size_t i = row_of(v[q[0]]), j = row_of(v[q[1]]);
      Vec3 xj = p.x[j];
      xj.x -= L * std::round((xj.x - p.x[i].x) / L);
      if (scene_.periodic_y) xj.y -= W * std::round((xj.y - p.x[i].y) / W);
      f.records.push_back({static_cast<std::uint32_t>(i),
                           static_cast<std::int32_t>(j),
                           p.x[i],
                           xj,
                           {v[q[2]] + v[q[5]], v[q[3]] + v[q[6]], v[q[4]] + v[q[7]]}});
      if (!pair_springs_known()) continue;
      // Below the cap (a margin of 1e-12 for the roundoff of the two norms) the spring is
      // -F_t / k_t exactly. At it the dumped |F_t| = mu |F_n| with the end-of-step F_n, a lower
      // bound of |k_t xi|, which the step capped at mu |F_n| with the half-step velocities:
      // taken at the bound, its share of the energy given apart.
      const double ft2 = v[q[5]] * v[q[5]] + v[q[6]] * v[q[6]] + v[q[7]] * v[q[7]];
      const double fn2 = v[q[2]] * v[q[2]] + v[q[3]] * v[q[3]] + v[q[4]] * v[q[4]];
      const double cap = k_.grain.mu * (1.0 - 1e-12);
      const double spring = ft2 / (2.0 * k_.grain.kt);
      f.tally.elastic_energy += spring;
      if (!(ft2 < cap * cap * fn2)) ++f.tally.springs_inexact, f.tally.elastic_inexact += spring;
    }
  }

  DumpText grains_;
  std::optional<DumpText> pairs_;
  const Scene& scene_;
  DerivedContacts k_;
  std::vector<std::pair<std::string, std::string>> prov_;
  std::string engine_;
  double wall_;
  std::int64_t id_offset_;
  std::size_t c_[14] = {};
  std::vector<std::array<std::size_t, 7>> walls_; // flag, force on the grain, contact point
};

std::string after(const std::string& text, const std::string& key) {
  const auto p = text.find(key);
  if (p == std::string::npos) return {};
  const auto b = p + key.size();
  return text.substr(b, text.find('\n', b) - b);
}

} // namespace

RunOutcome import_lammps(const std::string& dir_name, const std::string& output,
                         const LammpsImportOptions& o) {
  const fs::path dir(dir_name);
  const fs::path manifest_path = dir / lammps::kManifest;
  toml::table m;
  try {
    m = toml::parse(read_all(manifest_path, "export manifest"), manifest_path.string());
  } catch (const toml::parse_error& e) {
    throw InputError(manifest_path.string() + ": " + std::string(e.description()));
  }
  const long long format = m.at_path("export.format").value_or(0LL);
  if (format != lammps::kFormatVersion)
    throw InputError(manifest_path.string() + ": export.format = " + std::to_string(format) +
                     "; this chute reads " + std::to_string(lammps::kFormatVersion) +
                     " (export the scene again)");
  const Scene scene = load_scene_file((dir / lammps::kScene).string());
  const DerivedContacts c = derive_contacts(scene);
  const double dt = m.at_path("schedule.dt").value_or(kNaN);
  if (dt != c.dt)
    throw InputError(manifest_path.string() + ": schedule.dt = " + std::to_string(dt) +
                     " but this chute derives dt = " + std::to_string(c.dt) +
                     " for the scene (exported by chute " +
                     m.at_path("export.code_version").value_or<std::string>("?") +
                     "); export and import with the same chute");
  const lammps::Schedule sch = lammps::schedule_of(scene, c.dt);
  if (m.at_path("schedule.end_step").value_or(-1LL) != static_cast<long long>(sch.end_step))
    throw InputError(manifest_path.string() + ": schedule.end_step differs from the scene's");

  // Which LAMMPS ran: lammps.info (the input's `info` command), the log's first line when the
  // run left one (the update number is only there), the log's loop time.
  const std::string info = read_all(dir / lammps::kInfo, "LAMMPS output");
  std::string version = after(info, "LAMMPS version: ");
  std::string ranks = after(info, "Nprocs = ");
  ranks = ranks.substr(0, ranks.find(','));
  double wall = kNaN;
  std::string log_text;
  if (fs::exists(dir / "log.lammps")) {
    log_text = read_all(dir / "log.lammps", "LAMMPS log");
    if (log_text.rfind("LAMMPS (", 0) == 0) version = log_text.substr(8, log_text.find(')') - 8);
    const std::string loop = after(log_text, "Loop time of ");
    if (!loop.empty()) wall = std::atof(loop.c_str());
    // A resumed run (chute dem run-lammps) kept the logs before it: their loop times add up
    // (a session killed before its end wrote none).
    for (int k = 1; fs::exists(dir / ("log.lammps." + std::to_string(k))); ++k) {
      const std::string more =
          after(read_all(dir / ("log.lammps." + std::to_string(k)), "LAMMPS log"), "Loop time of ");
      if (!more.empty()) wall += std::atof(more.c_str());
    }
  }
  // Another LAMMPS may run the input the same or not: said, and recorded, not refused.
  const bool other_version = version != kLammpsTarget;
  if (other_version && !o.quiet)
    std::cerr << "chute dem import-lammps: warning: " << dir.string() << " was run by LAMMPS "
              << version << "; the input was written and checked for LAMMPS " << kLammpsTarget
              << "\n";
  std::string accepted;
  if (auto a = m.at_path("export.accepted_differences").as_array())
    for (const auto& e : *a)
      accepted += (accepted.empty() ? "" : "; ") + e.value_or<std::string>("");
  const std::string engine = "LAMMPS " + version;
  std::vector<std::pair<std::string, std::string>> prov = {
      {"engine", "LAMMPS"},
      {"engine_version", version},
      {"engine_ranks", ranks},
      {"engine_version_exported_for", kLammpsTarget},
      {"engine_input", read_all(dir / lammps::kInput, "LAMMPS input")},
      {"engine_folder", fs::absolute(dir).lexically_normal().string()},
      {"exported_by", m.at_path("export.chute_version").value_or<std::string>("?") + " (" +
                          m.at_path("export.code_version").value_or<std::string>("?") + ")"},
      {"export_command_line", m.at_path("export.command_line").value_or<std::string>("")},
      {"export_time", m.at_path("export.time").value_or<std::string>("")},
      {"scene_origin", m.at_path("export.scene_origin").value_or<std::string>("")},
      {"accepted_differences", accepted},
      {"not_from_engine",
       "pair contacts, the largest overlap and observables/elastic_energy are computed by chute "
       "from the dumped positions and forces (what it holds: elastic_energy_includes); wall "
       "forces, wall contacts and the contact forces of the stress are LAMMPS's (fix wall/gran "
       "contacts, compute pair/local: its dashpot term with end-of-step velocities)"}};
  const std::string pairs = m.at_path("files.pairs").value_or<std::string>("");
  DumpReplay replay(dir / lammps::kDump, pairs.empty() ? fs::path() : dir / pairs, scene,
                    std::move(prov), engine, wall, m.at_path("export.id_offset").value_or(0LL));
  RunOptions ro;
  ro.scene_path = (dir / lammps::kScene).string();
  ro.output = output;
  ro.quiet = o.quiet;
  ro.replay = &replay;
  RunControl ctl;
  ctl.overwrite = o.overwrite;
  return run_scene(ro, ctl);
}

} // namespace chute::dem
