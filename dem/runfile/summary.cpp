#include "chute/runfile/summary.hpp"

#include <hdf5.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "chute/common/error.hpp"
#include "chute/dem/io/h5.hpp"

namespace chute::runfile {
namespace {

namespace h5 = chute::dem::h5;

struct AttrCollector {
  std::vector<std::string> names;
  static herr_t visit(hid_t, const char* name, const H5A_info_t*, void* op) {
    static_cast<AttrCollector*>(op)->names.emplace_back(name);
    return 0;
  }
};

/// Text attributes (the regime and its provenance) are labels, never scalars.
bool is_text(hid_t obj, const std::string& name) {
  h5::Handle a(H5Aopen(obj, name.c_str(), H5P_DEFAULT), H5Aclose);
  if (!a) return false;
  h5::Handle t(H5Aget_type(a.id()), H5Tclose);
  return H5Tget_class(t.id()) == H5T_STRING;
}

const char* const kFixedDoubles[] = {"steady_since",   "duration",      "holdup",
                                     "angle_deg",      "length",        "width",
                                     "grain_friction", "wall_friction", "stiffness"};

} // namespace

double RunSummary::value(const std::string& key) const {
  auto it = scalars.find(key);
  if (it == scalars.end() || !std::isfinite(it->second.value))
    throw InputError(path + ": the run summary has no value for '" + key + "'");
  return it->second.value;
}

double RunSummary::stderr_of(const std::string& key) const {
  auto it = scalars.find(key);
  return it == scalars.end() ? std::numeric_limits<double>::quiet_NaN() : it->second.stderr_;
}

void write_run_summary(long long file_id, const RunSummary& s) {
  const hid_t file = static_cast<hid_t>(file_id);
  h5::attr(file, "chute_format", kFormatName);
  h5::attr(file, "chute_format_version", kFormatVersion);
  if (H5Lexists(file, "summary", H5P_DEFAULT) > 0) H5Ldelete(file, "summary", H5P_DEFAULT);
  const h5::Handle g = h5::create_group(file, "summary");
  h5::attr(g.id(), "state", s.state);
  h5::attr(g.id(), "steady", s.steady ? 1 : 0);
  h5::attr(g.id(), "regime", s.regime);
  if (!s.regime_at_run.empty()) h5::attr(g.id(), "regime_at_run", s.regime_at_run);
  if (!s.regime_classified_by.empty())
    h5::attr(g.id(), "regime_classified_by", s.regime_classified_by);
  const double fixed[] = {s.steady_since, s.duration,       s.holdup,        s.angle_deg, s.length,
                          s.width,        s.grain_friction, s.wall_friction, s.stiffness};
  for (size_t i = 0; i < std::size(kFixedDoubles); ++i)
    h5::attr(g.id(), kFixedDoubles[i], fixed[i]);
  for (const auto& [k, v] : s.scalars) {
    h5::attr(g.id(), k.c_str(), v.value);
    h5::attr(g.id(), (k + "_stderr").c_str(), v.stderr_);
  }
  const h5::Handle p = h5::create_group(g.id(), "profiles");
  for (const auto& [k, v] : s.profiles) h5::write(p.id(), k, v);
}

void write_run_summary_file(const std::string& path, const RunSummary& s) {
  h5::Quiet quiet;
  h5::Handle f(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose);
  if (!f) throw InputError("cannot create run file '" + path + "'");
  write_run_summary(f.id(), s);
}

RunSummary read_run_summary(const std::string& path) {
  h5::Quiet quiet;
  const h5::Handle f = h5::open_file(path, false);
  std::string fmt;
  if (!h5::read_attr(f.id(), "chute_format", fmt) || fmt != kFormatName)
    throw InputError("'" + path + "' is not a chute run file (no chute_format = \"chute-run\")");
  double version = 0;
  if (!h5::read_attr(f.id(), "chute_format_version", version))
    throw InputError("'" + path + "' has no chute_format_version");
  if (version > kFormatVersion)
    throw InputError("'" + path + "' has format version " + std::to_string(int(version)) +
                     ", newer than this chute reads (" + std::to_string(kFormatVersion) +
                     "); upgrade chute");
  if (H5Lexists(f.id(), "summary", H5P_DEFAULT) <= 0)
    throw InputError("'" + path + "' has no /summary (the run has not written one yet)");
  h5::Handle g(H5Gopen2(f.id(), "summary", H5P_DEFAULT), H5Gclose);
  if (!g) throw InputError("'" + path + "': /summary cannot be opened (damaged file)");

  RunSummary s;
  s.path = path;
  h5::read_attr(g.id(), "state", s.state);
  h5::read_attr(g.id(), "regime", s.regime);
  h5::read_attr(g.id(), "regime_at_run", s.regime_at_run);
  h5::read_attr(g.id(), "regime_classified_by", s.regime_classified_by);
  double steady = 0;
  h5::read_attr(g.id(), "steady", steady);
  s.steady = steady != 0;
  double* fixed[] = {&s.steady_since, &s.duration,       &s.holdup,        &s.angle_deg, &s.length,
                     &s.width,        &s.grain_friction, &s.wall_friction, &s.stiffness};
  for (size_t i = 0; i < std::size(kFixedDoubles); ++i)
    if (h5::read_attr(g.id(), kFixedDoubles[i], *fixed[i]) && fixed[i] == &s.width)
      s.width_recorded = true;

  AttrCollector names;
  hsize_t idx = 0;
  H5Aiterate2(g.id(), H5_INDEX_NAME, H5_ITER_INC, &idx, &AttrCollector::visit, &names);
  for (const auto& n : names.names) {
    bool fixed_name = n == "state" || n == "regime" || n == "steady" || is_text(g.id(), n);
    for (const char* k : kFixedDoubles) fixed_name = fixed_name || n == k;
    const std::string suffix = "_stderr";
    if (fixed_name || (n.size() > suffix.size() &&
                       n.compare(n.size() - suffix.size(), suffix.size(), suffix) == 0))
      continue;
    Scalar sc;
    h5::read_attr(g.id(), n.c_str(), sc.value);
    h5::read_attr(g.id(), (n + suffix).c_str(), sc.stderr_);
    s.scalars[n] = sc;
  }
  if (H5Lexists(g.id(), "profiles", H5P_DEFAULT) > 0) {
    h5::Handle p(H5Gopen2(g.id(), "profiles", H5P_DEFAULT), H5Gclose);
    H5G_info_t info{};
    H5Gget_info(p.id(), &info);
    for (hsize_t i = 0; i < info.nlinks; ++i) {
      char name[256];
      if (H5Lget_name_by_idx(p.id(), ".", H5_INDEX_NAME, H5_ITER_INC, i, name, sizeof name,
                             H5P_DEFAULT) < 0)
        continue;
      if (!h5::Handle(H5Dopen2(p.id(), name, H5P_DEFAULT), H5Dclose)) continue; // not a dataset
      s.profiles[name] = h5::read<double>(p.id(), name, nullptr, 1); // names file and profile
    }
  }
  return s;
}

SpinUpSeries read_spin_up_series(const std::string& path) {
  h5::Quiet quiet;
  const h5::Handle f = h5::open_file(path, false);
  auto series = [&](hid_t g, const std::string& t, const std::string& v, const std::string& what) {
    std::pair<std::vector<double>, std::vector<double>> out{h5::read<double>(g, t, nullptr, 1),
                                                            h5::read<double>(g, v, nullptr, 1)};
    if (out.first.size() != out.second.size())
      throw InputError("'" + path + "': " + what + " has " + std::to_string(out.first.size()) +
                       " times and " + std::to_string(out.second.size()) +
                       " values (damaged file)");
    return out;
  };
  SpinUpSeries s;
  double angle = std::numeric_limits<double>::quiet_NaN(), offset = 0.0;
  if (h5::exists(f.id(), "summary")) h5::read_attr(h5::open_group(f.id(), "summary").id(), "angle_deg", angle);
  if (h5::exists(f.id(), "initial") &&
      !h5::read_attr(h5::open_group(f.id(), "initial").id(), "time_offset", offset))
    throw InputError("'" + path + "': /initial has no time_offset (damaged run file)");
  if (h5::exists(f.id(), "initial")) {
    if (!h5::exists(f.id(), "history")) {
      s.from_rest = false;
      s.why = "a continuation without /history (export it with chute dem export)";
    } else {
      const h5::Handle hg = h5::open_group(f.id(), "history");
      long long n = 0;
      h5::read_attr(hg.id(), "sources", n);
      std::string missing;
      h5::read_attr(hg.id(), "missing", missing);
      if (!missing.empty()) s.from_rest = false, s.why = "a source of its chain is missing: " + missing;
      // source1 is the nearest source, sourceN the one started from rest: walk back to front.
      for (long long k = std::min<long long>(n, 1000); k >= 1 && s.from_rest; --k) {
        const std::string name = "source" + std::to_string(k);
        if (!h5::exists(hg.id(), name + "/time")) {
          s.from_rest = false, s.why = "/history/" + name + " has no V_L series";
          break;
        }
        const h5::Handle g = h5::open_group(hg.id(), name);
        double a = angle, t0 = 0.0, until = std::numeric_limits<double>::infinity();
        h5::read_attr(g.id(), "angle_deg", a);
        h5::read_attr(g.id(), "time_offset", t0);
        h5::read_attr(g.id(), "continued_at", until);
        if (std::isfinite(angle) && std::abs(a - angle) > 1e-9) {
          s.from_rest = false;
          s.why = "its chain starts at another angle (" + std::to_string(a) + " deg)";
          break;
        }
        const auto [t, v] = series(g.id(), "time", "V_L", "/history/" + name);
        for (size_t i = 0; i < t.size() && t[i] <= until; ++i)
          s.time.push_back(t0 + t[i]), s.v_l.push_back(v[i]);
      }
    }
  }
  const auto [t, v] = series(f.id(), "observables/V_L/time", "observables/V_L/value", "/observables/V_L");
  for (size_t i = 0; i < t.size(); ++i) s.time.push_back(offset + t[i]), s.v_l.push_back(v[i]);
  // From rest, gravity (g = 1) accelerates the mean flow by at most t: a series that starts
  // faster began from a moving state the file does not record (e.g. initial.lammps_data).
  if (s.from_rest && !s.time.empty() && std::abs(s.v_l.front()) > s.time.front() + 1.0) {
    s.from_rest = false;
    s.why = "its V_L series starts at " + std::to_string(s.v_l.front()) + " at t = " +
            std::to_string(s.time.front()) + ", faster than g t: not from rest";
  }
  if (!s.from_rest) s.time.clear(), s.v_l.clear();
  return s;
}

} // namespace chute::runfile
