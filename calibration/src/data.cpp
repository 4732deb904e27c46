#include "chute/calibration/data.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <numbers>
#include <sstream>

#include "chute/common/error.hpp"
#include "chute/laws/closures.hpp"

namespace chute::calibration {

std::string to_string(Boundary b) {
  switch (b) {
  case Boundary::basal:
    return "basal";
  case Boundary::wall:
    return "wall";
  default:
    return "unspecified";
  }
}

namespace {

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::string cell;
  std::istringstream is(line);
  while (std::getline(is, cell, ',')) out.push_back(trim(cell));
  if (!line.empty() && line.back() == ',') out.push_back("");
  return out;
}

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}

constexpr double kDeg = std::numbers::pi / 180.0;

bool looks_like_hdf5(const std::string& path) {
  auto ends = [&](const std::string& ext) {
    return path.size() >= ext.size() && lower(path.substr(path.size() - ext.size())) == ext;
  };
  if (ends(".h5") || ends(".hdf5") || ends(".he5")) return true;
  std::ifstream in(path, std::ios::binary);
  char sig[8] = {0};
  in.read(sig, 8);
  return in.gcount() == 8 && std::string(sig, 8) == std::string("\211HDF\r\n\032\n", 8);
}

std::string num(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

} // namespace

// ---------------------------------------------------------------- CSV
bool CsvTable::has(const std::string& c) const {
  return std::find(header.begin(), header.end(), c) != header.end();
}

std::size_t CsvTable::column(const std::string& c) const {
  auto it = std::find(header.begin(), header.end(), c);
  if (it == header.end()) {
    std::string h;
    for (const auto& x : header) h += (h.empty() ? "" : ",") + x;
    throw InputError(path + ": missing column '" + c + "' (header: " + h + ")");
  }
  return std::size_t(it - header.begin());
}

std::string CsvTable::where(std::size_t row) const {
  return path + ":" + std::to_string(lines[row]);
}

double CsvTable::number(std::size_t row, std::size_t col) const {
  const std::string& cell = rows[row][col];
  if (cell.empty()) throw InputError(where(row) + ": column '" + header[col] + "' is empty");
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(cell.c_str(), &end);
  if (end == cell.c_str() || *end != '\0')
    throw InputError(where(row) + ": column '" + header[col] + "' = '" + cell +
                     "' is not a number");
  if (std::isnan(v))
    throw InputError(where(row) + ": column '" + header[col] +
                     "' is NaN; allowed: a finite number");
  if (!std::isfinite(v) || errno == ERANGE)
    throw InputError(where(row) + ": column '" + header[col] + "' = '" + cell +
                     "' is not finite; allowed: a finite number");
  return v;
}

CsvTable parse_csv(const std::string& text, const std::string& path) {
  CsvTable t;
  t.path = path;
  std::istringstream is(text);
  std::string line;
  std::size_t lineno = 0;
  while (std::getline(is, line)) {
    ++lineno;
    const std::string tl = trim(line);
    if (tl.empty() || tl[0] == '#') continue;
    auto cells = split(tl);
    if (t.header.empty()) {
      for (auto& c : cells) {
        if (c.empty())
          throw InputError(path + ":" + std::to_string(lineno) +
                           ": empty column name in the header");
        if (std::count(t.header.begin(), t.header.end(), c))
          throw InputError(path + ":" + std::to_string(lineno) + ": column '" + c +
                           "' appears twice");
        t.header.push_back(c);
      }
      continue;
    }
    if (cells.size() != t.header.size())
      throw InputError(path + ":" + std::to_string(lineno) + ": " + std::to_string(cells.size()) +
                       " fields, the header has " + std::to_string(t.header.size()));
    t.rows.push_back(std::move(cells));
    t.lines.push_back(lineno);
  }
  if (t.header.empty()) throw InputError(path + ": empty table (no header line)");
  if (t.rows.empty()) throw InputError(path + ": the table has a header but no data rows");
  return t;
}

CsvTable read_csv(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError("cannot open '" + path + "' (missing or unreadable)");
  std::ostringstream os;
  os << in.rdbuf();
  return parse_csv(os.str(), path);
}

TableKind table_kind(const CsvTable& t) {
  if (t.has("Fr") || t.has("mu")) return TableKind::friction;
  if (t.has("V_L") && t.has("H")) return TableKind::scaling;
  if (t.has("holdup") || t.has("angle_deg")) return TableKind::runs;
  std::string h;
  for (const auto& x : t.header) h += (h.empty() ? "" : ",") + x;
  throw InputError(t.path + ": unknown table (header: " + h +
                   "); accepted headers: Fr,mu,sigma[,boundary] (friction), H,theta_deg,V_L,sigma "
                   "(scaling) or holdup,angle_deg,<summary keys> (runs)");
}

std::vector<FrictionPoint> friction_points_from_table(const CsvTable& t) {
  const std::size_t cf = t.column("Fr"), cm = t.column("mu"), cs = t.column("sigma");
  const bool hb = t.has("boundary");
  const std::size_t cb = hb ? t.column("boundary") : 0;
  std::vector<FrictionPoint> out;
  for (std::size_t r = 0; r < t.rows.size(); ++r) {
    FrictionPoint p;
    p.fr = t.number(r, cf);
    p.mu = t.number(r, cm);
    p.sigma = t.number(r, cs);
    p.source = t.where(r);
    if (!(p.fr > 0.0))
      throw InputError(t.where(r) + ": " + out_of_range_message("Fr", t.rows[r][cf], "> 0"));
    if (!(p.sigma > 0.0))
      throw InputError(t.where(r) + ": " + out_of_range_message("sigma", t.rows[r][cs], "> 0"));
    if (hb) {
      const std::string b = lower(t.rows[r][cb]);
      if (b == "basal" || b == "b" || b == "bottom")
        p.boundary = Boundary::basal;
      else if (b == "wall" || b == "w" || b == "side" || b == "sidewall")
        p.boundary = Boundary::wall;
      else
        throw InputError(
            t.where(r) + ": " +
            out_of_range_message("boundary", "'" + t.rows[r][cb] + "'", "basal or wall"));
    }
    out.push_back(p);
  }
  return out;
}

std::vector<ScalingPoint> scaling_points_from_table(const CsvTable& t) {
  const std::size_t ch = t.column("H"), ct = t.column("theta_deg"), cv = t.column("V_L"),
                    cs = t.column("sigma");
  std::vector<ScalingPoint> out;
  for (std::size_t r = 0; r < t.rows.size(); ++r) {
    ScalingPoint p;
    p.holdup = t.number(r, ch);
    const double th = t.number(r, ct);
    p.v_l = t.number(r, cv);
    p.sigma = t.number(r, cs);
    p.theta = th * kDeg;
    p.source = t.where(r);
    if (!(p.holdup > 0.0))
      throw InputError(t.where(r) + ": " + out_of_range_message("H", t.rows[r][ch], "> 0"));
    if (!(th > 0.0 && th < 90.0))
      throw InputError(t.where(r) + ": " +
                       out_of_range_message("theta_deg", t.rows[r][ct], "(0, 90)"));
    if (!(p.sigma > 0.0))
      throw InputError(t.where(r) + ": " + out_of_range_message("sigma", t.rows[r][cs], "> 0"));
    out.push_back(p);
  }
  return out;
}

std::vector<runfile::RunSummary> runs_from_table(const CsvTable& t) {
  const std::size_t ch = t.column("holdup"), ca = t.column("angle_deg");
  std::vector<runfile::RunSummary> out;
  for (std::size_t r = 0; r < t.rows.size(); ++r) {
    runfile::RunSummary s;
    s.path = t.where(r);
    s.holdup = t.number(r, ch);
    s.angle_deg = t.number(r, ca);
    s.steady = true;
    s.state = "steady";
    for (std::size_t c = 0; c < t.header.size(); ++c) {
      const std::string& k = t.header[c];
      if (c == ch || c == ca || t.rows[r][c].empty()) continue; // empty cell: missing value
      if (k == "steady") {
        s.steady = t.number(r, c) != 0.0;
        s.state = s.steady ? "steady" : "running";
        continue;
      }
      if (k == "regime" || k == "state" || k == "name" || k == "path") {
        if (k == "regime") s.regime = t.rows[r][c];
        if (k == "state") s.state = t.rows[r][c];
        continue;
      }
      const double v = t.number(r, c);
      if (k == "width")
        s.width = v;
      else if (k == "wall_friction")
        s.wall_friction = v;
      else if (k == "grain_friction")
        s.grain_friction = v;
      else if (k == "length")
        s.length = v;
      else if (k.size() > 7 && k.compare(k.size() - 7, 7, "_stderr") == 0)
        s.scalars[k.substr(0, k.size() - 7)].stderr_ = v;
      else
        s.scalars[k].value = v;
    }
    if (!(s.holdup > 0.0))
      throw InputError(t.where(r) + ": " + out_of_range_message("holdup", t.rows[r][ch], "> 0"));
    if (!(s.angle_deg > 0.0 && s.angle_deg < 90.0))
      throw InputError(t.where(r) + ": " +
                       out_of_range_message("angle_deg", t.rows[r][ca], "(0, 90)"));
    out.push_back(std::move(s));
  }
  return out;
}

// ---------------------------------------------------------------- inputs
InputSet read_inputs(const std::vector<std::string>& paths, bool include_unsteady) {
  if (paths.empty()) throw InputError("no input files given");
  // One file given twice would count twice in every fit (and shrink the errors): refused, by
  // canonical path, so "a.h5", "./a.h5" and a link to it are the same file.
  std::map<std::string, std::string> seen; // canonical path -> as given
  for (const auto& path : paths) {
    std::error_code ec;
    const std::filesystem::path canon = std::filesystem::weakly_canonical(path, ec);
    const std::string key = ec ? path : canon.string();
    const auto [it, fresh] = seen.emplace(key, path);
    if (!fresh)
      throw InputError("input '" + path + "' is the same file as input '" + it->second + "' (" +
                       key + "); each input file may be given once (twice, it would count " +
                       "twice in the fits)");
  }
  InputSet in;
  auto take_run = [&](runfile::RunSummary s) {
    if (!s.steady && include_unsteady && s.state != "running" && s.state != "tripped") {
      in.unsteady_included.push_back(s.path);
    } else if (!s.steady) {
      in.skipped.push_back({s.path, "not steady (state = " + s.state + ")"});
      return;
    }
    if (s.regime == "arrested") { // a bed at rest: static friction, no flow law to fit
      in.skipped.push_back({s.path, "arrested (V_L = 0: the onset angle is data, the fits are not)"});
      return;
    }
    in.runs.push_back(std::move(s));
  };
  for (const auto& path : paths) {
    if (looks_like_hdf5(path)) {
      take_run(runfile::read_run_summary(path));
      in.run_sources.push_back(path);
      continue;
    }
    const CsvTable t = read_csv(path);
    switch (table_kind(t)) {
    case TableKind::friction: {
      auto pts = friction_points_from_table(t);
      in.friction_points.insert(in.friction_points.end(), pts.begin(), pts.end());
      in.friction_tables.push_back(path);
      break;
    }
    case TableKind::scaling: {
      auto pts = scaling_points_from_table(t);
      in.scaling_points.insert(in.scaling_points.end(), pts.begin(), pts.end());
      in.scaling_tables.push_back(path);
      break;
    }
    case TableKind::runs:
      for (auto& s : runs_from_table(t)) take_run(std::move(s));
      in.run_sources.push_back(path);
      break;
    }
  }
  return in;
}

namespace {
// Value and positive standard error of a key, or a reason why not.
bool usable(const runfile::RunSummary& s, const std::string& key, std::string& why) {
  if (!s.has(key)) {
    why = "no " + key;
    return false;
  }
  const double e = s.stderr_of(key);
  if (!(e > 0.0) || !std::isfinite(e)) {
    why = key + "_stderr = " + num(e) + " (a positive standard error is needed for the weights)";
    return false;
  }
  return true;
}
} // namespace

std::vector<FrictionPoint> friction_points_from_runs(const std::vector<runfile::RunSummary>& runs,
                                                     std::vector<SkippedInput>& skipped) {
  std::vector<FrictionPoint> out;
  for (const auto& s : runs) {
    const double theta = s.angle_deg * kDeg;
    struct Side {
      Boundary b;
      const char *mu, *fr, *v;
    };
    for (const Side side : {Side{Boundary::basal, "mu_b", "Fr_b", "V_b"},
                            Side{Boundary::wall, "mu_w", "Fr_w", "V_w"}}) {
      std::string why;
      if (!usable(s, side.mu, why)) {
        skipped.push_back({s.path, to_string(side.b) + " friction point: " + why});
        continue;
      }
      double fr = std::numeric_limits<double>::quiet_NaN();
      if (s.has(side.fr))
        fr = s.value(side.fr);
      else if (s.has(side.v) && s.holdup > 0 && std::isfinite(theta))
        fr = laws::froude(s.value(side.v), s.holdup, theta); // paper, sec. 6
      if (!std::isfinite(fr)) {
        skipped.push_back({s.path, to_string(side.b) + " friction point: no " + side.fr +
                                       " and no " + side.v + " to compute it"});
        continue;
      }
      if (!(fr > 0.0)) {
        skipped.push_back({s.path, to_string(side.b) + " friction point: " + side.fr + " = " +
                                       num(fr) + " (must be > 0)"});
        continue;
      }
      out.push_back({fr, s.value(side.mu), s.stderr_of(side.mu), side.b, s.path});
    }
  }
  return out;
}

std::vector<ScalingPoint> scaling_points_from_runs(const std::vector<runfile::RunSummary>& runs,
                                                   std::vector<SkippedInput>& skipped) {
  std::vector<ScalingPoint> out;
  for (const auto& s : runs) {
    std::string why;
    if (!usable(s, "V_L", why)) {
      skipped.push_back({s.path, "scaling point: " + why});
      continue;
    }
    if (!(s.holdup > 0.0) || !(s.angle_deg > 0.0)) {
      skipped.push_back({s.path, "scaling point: holdup or angle_deg missing"});
      continue;
    }
    out.push_back({s.holdup, s.angle_deg * kDeg, s.value("V_L"), s.stderr_of("V_L"), s.path});
  }
  return out;
}

double common_wall_friction(const std::vector<runfile::RunSummary>& runs) {
  double value = std::numeric_limits<double>::quiet_NaN();
  std::string first;
  for (const auto& s : runs) {
    if (!std::isfinite(s.wall_friction)) continue;
    if (std::isnan(value)) {
      value = s.wall_friction;
      first = s.path;
    } else if (std::abs(s.wall_friction - value) > 1e-12 * std::max(1.0, std::abs(value))) {
      throw InputError(
          "the runs have different wall_friction (" + num(value) + " in " + first + ", " +
          num(s.wall_friction) + " in " + s.path +
          "): one mu_sat cannot be fixed for all; pass --mu-sat VALUE or --mu-sat free");
    }
  }
  return value;
}

} // namespace chute::calibration
