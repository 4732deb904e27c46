// LAMMPS data files, atom_style sphere (format: LAMMPS manual, read_data command).
#include "chute/dem/lammps_data.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <numeric>
#include <sstream>
#include <unordered_map>
#include <vector>

#include "chute/common/error.hpp"
#include "chute/dem/units.hpp"

namespace chute::dem {

namespace {

std::string strip_comment(const std::string& line) {
  const auto hash = line.find('#');
  return hash == std::string::npos ? line : line.substr(0, hash);
}

std::string comment_of(const std::string& line) {
  const auto hash = line.find('#');
  if (hash == std::string::npos) return {};
  std::istringstream is(line.substr(hash + 1));
  std::string word;
  is >> word;
  return word;
}

std::vector<std::string> words(const std::string& s) {
  std::istringstream is(s);
  std::vector<std::string> out;
  for (std::string w; is >> w;) out.push_back(w);
  return out;
}

class Reader {
public:
  explicit Reader(std::string path) : path_(std::move(path)) {}
  [[noreturn]] void fail(std::size_t line, const std::string& what) const {
    std::ostringstream os;
    os << "LAMMPS data file " << path_ << ", line " << line << ": " << what;
    throw InputError(os.str());
  }
  double number(std::size_t line, const std::string& w, const char* field) const {
    std::size_t used = 0;
    double v = 0;
    try {
      v = std::stod(w, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != w.size() || !std::isfinite(v))
      fail(line, std::string(field) + " = '" + w + "' is not a finite number");
    return v;
  }
  long long integer(std::size_t line, const std::string& w, const char* field) const {
    std::size_t used = 0;
    long long v = 0;
    try {
      v = std::stoll(w, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != w.size()) fail(line, std::string(field) + " = '" + w + "' is not an integer");
    return v;
  }

private:
  std::string path_;
};

struct AtomRow {
  std::int64_t id;
  double d, density;
  Vec3 x;
  int ix = 0, iy = 0;
};

bool is_section_name(const std::string& s) {
  static const char* names[] = {"Atoms",         "Velocities",  "Masses",      "Bonds",
                                "Angles",        "Dihedrals",   "Impropers",   "Ellipsoids",
                                "Lines",         "Triangles",   "Bodies",      "Pair Coeffs",
                                "PairIJ Coeffs", "Bond Coeffs", "Angle Coeffs"};
  for (const char* n : names)
    if (s == n) return true;
  return false;
}

} // namespace

Particles read_lammps_data(const std::string& path, LammpsBox* box_out) {
  std::ifstream in(path);
  if (!in) throw InputError("LAMMPS data file " + path + ": cannot be opened");
  const Reader rd(path);
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);) {
    if (!l.empty() && l.back() == '\r') l.pop_back();
    lines.push_back(l);
  }
  if (lines.empty()) rd.fail(1, "empty file (the first line is a title, then the header)");

  long long n_atoms = -1, n_types = -1;
  LammpsBox box;
  bool have_x = false, have_y = false, have_z = false;
  std::size_t k = 1; // line 1 is the title, always skipped
  // Header: until the first section keyword.
  for (; k < lines.size(); ++k) {
    const std::string body = strip_comment(lines[k]);
    const auto w = words(body);
    if (w.empty()) continue;
    std::string joined;
    for (const auto& s : w) joined += (joined.empty() ? "" : " ") + s;
    if (is_section_name(joined)) break;
    const std::size_t ln = k + 1;
    if (w.size() == 2 && w[1] == "atoms") {
      n_atoms = rd.integer(ln, w[0], "atoms");
      if (n_atoms <= 0) rd.fail(ln, "atoms = " + w[0] + " is out of range; allowed: >= 1");
    } else if (w.size() == 3 && w[1] == "atom" && w[2] == "types") {
      n_types = rd.integer(ln, w[0], "atom types");
      if (n_types <= 0) rd.fail(ln, "atom types = " + w[0] + " is out of range; allowed: >= 1");
    } else if (w.size() == 4 && w[2].size() == 3 && w[3].size() == 3 && w[2].substr(1) == "lo" &&
               w[3].substr(1) == "hi" && w[2][0] == w[3][0] &&
               (w[2][0] == 'x' || w[2][0] == 'y' || w[2][0] == 'z')) {
      const double lo = rd.number(ln, w[0], "lo"), hi = rd.number(ln, w[1], "hi");
      if (!(hi > lo)) rd.fail(ln, w[2] + " " + w[3] + ": hi must be greater than lo");
      if (w[2][0] == 'x') box.xlo = lo, box.xhi = hi, have_x = true;
      if (w[2][0] == 'y') box.ylo = lo, box.yhi = hi, have_y = true;
      if (w[2][0] == 'z') box.zlo = lo, box.zhi = hi, have_z = true;
    } else if (w.size() == 2 && (w[1] == "bonds" || w[1] == "angles" || w[1] == "dihedrals" ||
                                 w[1] == "impropers" || w[1] == "ellipsoids")) {
      if (rd.integer(ln, w[0], w[1].c_str()) != 0)
        rd.fail(ln, "'" + joined + "': atom_style sphere has no " + w[1]);
    } else {
      rd.fail(ln, "unknown or malformed header line '" + joined +
                      "' (expected 'N atoms', 'N atom types', 'lo hi xlo xhi' etc.)");
    }
  }
  const std::size_t header_end = k + 1;
  if (n_atoms < 0) rd.fail(header_end, "header has no 'N atoms' line before the first section");
  if (n_types < 0) n_types = 1;
  if (!have_x || !have_y || !have_z)
    rd.fail(header_end, "header lacks one of the 'xlo xhi', 'ylo yhi', 'zlo zhi' lines");

  std::vector<AtomRow> atoms;
  std::unordered_map<std::int64_t, std::size_t> index; // id -> row
  struct VelRow {
    Vec3 v, w;
    bool spin = false;
  };
  std::unordered_map<std::int64_t, VelRow> vels;
  bool seen_atoms = false, seen_vel = false;
  while (k < lines.size()) {
    const std::size_t sec_line = k + 1;
    const auto sw = words(strip_comment(lines[k]));
    std::string name;
    for (const auto& s : sw) name += (name.empty() ? "" : " ") + s;
    const std::string style = comment_of(lines[k]);
    ++k;
    if (name.empty()) continue;
    if (!is_section_name(name))
      rd.fail(sec_line, "expected a section keyword, found '" + name + "'");
    if (name != "Atoms" && name != "Velocities" && name != "Masses")
      rd.fail(sec_line, "section '" + name +
                            "' is not supported (atom_style sphere: Atoms, "
                            "Velocities, Masses)");
    if (name == "Atoms" && !style.empty() && style != "sphere")
      rd.fail(sec_line,
              "Atoms section is of style '" + style + "'; only atom_style sphere is read");
    if ((name == "Atoms" && seen_atoms) || (name == "Velocities" && seen_vel))
      rd.fail(sec_line, "section '" + name + "' appears twice");
    // Section body: a blank line, then rows until a blank line followed by a keyword or EOF.
    const long long rows = name == "Masses" ? n_types : n_atoms;
    long long got = 0;
    for (; k < lines.size() && got < rows; ++k) {
      const std::size_t ln = k + 1;
      const auto w = words(strip_comment(lines[k]));
      if (w.empty()) continue;
      std::string joined;
      for (const auto& s : w) joined += (joined.empty() ? "" : " ") + s;
      if (is_section_name(joined))
        rd.fail(ln, "section '" + name + "' has " + std::to_string(got) + " rows; the header " +
                        "promises " + std::to_string(rows));
      ++got;
      if (name == "Masses") {
        if (w.size() != 2)
          rd.fail(ln,
                  "Masses row needs 'type mass', found " + std::to_string(w.size()) + " columns");
        continue;
      }
      if (name == "Atoms") {
        if (w.size() != 7 && w.size() != 10)
          rd.fail(ln, "Atoms row needs 7 columns 'id type diameter density x y z' (or 10 with "
                      "image flags), found " +
                          std::to_string(w.size()));
        AtomRow a;
        a.id = rd.integer(ln, w[0], "id");
        if (a.id <= 0) rd.fail(ln, "id = " + w[0] + " is out of range; allowed: >= 1");
        const long long type = rd.integer(ln, w[1], "type");
        if (type < 1 || type > n_types)
          rd.fail(ln, "type = " + w[1] + " is out of range; allowed: [1, " +
                          std::to_string(n_types) + "]");
        a.d = rd.number(ln, w[2], "diameter");
        if (!(a.d > 0))
          rd.fail(ln, "diameter = " + w[2] +
                          " is out of range; allowed: > 0 (point particles are not grains)");
        a.density = rd.number(ln, w[3], "density");
        if (!(a.density > 0)) rd.fail(ln, "density = " + w[3] + " is out of range; allowed: > 0");
        a.x = {rd.number(ln, w[4], "x"), rd.number(ln, w[5], "y"), rd.number(ln, w[6], "z")};
        if (w.size() == 10) {
          a.ix = static_cast<int>(rd.integer(ln, w[7], "ix"));
          a.iy = static_cast<int>(rd.integer(ln, w[8], "iy"));
          (void)rd.integer(ln, w[9], "iz");
        }
        if (!index.emplace(a.id, atoms.size()).second)
          rd.fail(ln, "atom id " + w[0] + " appears twice");
        atoms.push_back(a);
      } else {
        if (w.size() != 4 && w.size() != 7)
          rd.fail(ln, "Velocities row needs 'id vx vy vz' or 'id vx vy vz wx wy wz', found " +
                          std::to_string(w.size()) + " columns");
        const std::int64_t id = rd.integer(ln, w[0], "id");
        VelRow v;
        v.v = {rd.number(ln, w[1], "vx"), rd.number(ln, w[2], "vy"), rd.number(ln, w[3], "vz")};
        if (w.size() == 7) {
          v.spin = true;
          v.w = {rd.number(ln, w[4], "wx"), rd.number(ln, w[5], "wy"), rd.number(ln, w[6], "wz")};
        }
        if (!vels.emplace(id, v).second)
          rd.fail(ln, "velocity of atom id " + w[0] + " given twice");
      }
    }
    if (got < rows)
      rd.fail(k, "section '" + name + "' ends after " + std::to_string(got) +
                     " rows; the header promises " + std::to_string(rows));
    if (name == "Atoms") seen_atoms = true;
    if (name == "Velocities") seen_vel = true;
  }
  if (!seen_atoms) rd.fail(lines.size(), "file has no Atoms section");
  for (const auto& [id, v] : vels)
    if (!index.count(id))
      rd.fail(lines.size(), "Velocities section names atom id " + std::to_string(id) +
                                ", which is not in the Atoms section");

  std::vector<std::size_t> order(atoms.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::sort(order.begin(), order.end(), [&](auto a, auto b) { return atoms[a].id < atoms[b].id; });
  Particles p;
  for (const std::size_t r : order) {
    const AtomRow& a = atoms[r];
    const double mass = a.density * kPi / 6.0 * a.d * a.d * a.d;
    const auto it = vels.find(a.id);
    p.add(a.id, a.x, 0.5 * a.d, mass, it != vels.end() ? it->second.v : Vec3{});
    if (it != vels.end() && it->second.spin) p.w.back() = it->second.w;
    p.img_x.back() = a.ix;
    p.img_y.back() = a.iy;
  }
  if (box_out) *box_out = box;
  return p;
}

void write_lammps_data(const std::string& path, const Particles& p, const LammpsBox& box,
                       const std::string& title) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (!f) throw InputError("LAMMPS data file " + path + ": cannot be written");
  std::fprintf(f, "%s (atom_style sphere, written by chute)\n\n", title.c_str());
  std::fprintf(f, "%zu atoms\n1 atom types\n\n", p.size());
  std::fprintf(f, "%.17g %.17g xlo xhi\n%.17g %.17g ylo yhi\n%.17g %.17g zlo zhi\n\n", box.xlo,
               box.xhi, box.ylo, box.yhi, box.zlo, box.zhi);
  std::fprintf(f, "Atoms # sphere\n\n");
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double d = 2.0 * p.r[i];
    const double density = p.m[i] / (kPi / 6.0 * d * d * d);
    std::fprintf(f, "%lld 1 %.17g %.17g %.17g %.17g %.17g %d %d 0\n",
                 static_cast<long long>(p.id[i]), d, density, p.x[i].x, p.x[i].y, p.x[i].z,
                 p.img_x[i], p.img_y[i]);
  }
  std::fprintf(f, "\nVelocities\n\n");
  for (std::size_t i = 0; i < p.size(); ++i)
    std::fprintf(f, "%lld %.17g %.17g %.17g %.17g %.17g %.17g\n", static_cast<long long>(p.id[i]),
                 p.v[i].x, p.v[i].y, p.v[i].z, p.w[i].x, p.w[i].y, p.w[i].z);
  const bool ok = std::fclose(f) == 0;
  if (!ok) throw InputError("LAMMPS data file " + path + ": write failed");
}

} // namespace chute::dem
