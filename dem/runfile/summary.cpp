#include "chute/runfile/summary.hpp"

#include <hdf5.h>

#include "chute/common/error.hpp"

namespace chute::runfile {
namespace {

// RAII for HDF5 handles: each closes with its own function.
struct H5Handle {
  hid_t id = -1;
  herr_t (*closer)(hid_t) = nullptr;
  H5Handle(hid_t i, herr_t (*c)(hid_t)) : id(i), closer(c) {}
  H5Handle(const H5Handle&) = delete;
  H5Handle& operator=(const H5Handle&) = delete;
  ~H5Handle() {
    if (id >= 0 && closer) closer(id);
  }
  explicit operator bool() const { return id >= 0; }
};

// Silences HDF5's error stack printing for the scope (we report our own messages).
struct QuietHdf5 {
  H5E_auto2_t func = nullptr;
  void* data = nullptr;
  QuietHdf5() {
    H5Eget_auto2(H5E_DEFAULT, &func, &data);
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  }
  ~QuietHdf5() { H5Eset_auto2(H5E_DEFAULT, func, data); }
};

void put_double(hid_t obj, const char* name, double v) {
  if (H5Aexists(obj, name) > 0) H5Adelete(obj, name);
  H5Handle space(H5Screate(H5S_SCALAR), H5Sclose);
  H5Handle attr(H5Acreate2(obj, name, H5T_NATIVE_DOUBLE, space.id, H5P_DEFAULT, H5P_DEFAULT),
                H5Aclose);
  H5Awrite(attr.id, H5T_NATIVE_DOUBLE, &v);
}

void put_int(hid_t obj, const char* name, long long v) {
  if (H5Aexists(obj, name) > 0) H5Adelete(obj, name);
  H5Handle space(H5Screate(H5S_SCALAR), H5Sclose);
  H5Handle attr(H5Acreate2(obj, name, H5T_NATIVE_LLONG, space.id, H5P_DEFAULT, H5P_DEFAULT),
                H5Aclose);
  H5Awrite(attr.id, H5T_NATIVE_LLONG, &v);
}

void put_string(hid_t obj, const char* name, const std::string& s) {
  if (H5Aexists(obj, name) > 0) H5Adelete(obj, name);
  H5Handle type(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(type.id, s.empty() ? 1 : s.size());
  H5Tset_strpad(type.id, H5T_STR_NULLTERM);
  H5Handle space(H5Screate(H5S_SCALAR), H5Sclose);
  H5Handle attr(H5Acreate2(obj, name, type.id, space.id, H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  std::string padded = s.empty() ? std::string(1, '\0') : s;
  H5Awrite(attr.id, type.id, padded.data());
}

bool get_double(hid_t obj, const char* name, double& v) {
  if (H5Aexists(obj, name) <= 0) return false;
  H5Handle attr(H5Aopen(obj, name, H5P_DEFAULT), H5Aclose);
  return attr && H5Aread(attr.id, H5T_NATIVE_DOUBLE, &v) >= 0;
}

bool get_string(hid_t obj, const char* name, std::string& s) {
  if (H5Aexists(obj, name) <= 0) return false;
  H5Handle attr(H5Aopen(obj, name, H5P_DEFAULT), H5Aclose);
  if (!attr) return false;
  H5Handle ftype(H5Aget_type(attr.id), H5Tclose);
  if (H5Tget_class(ftype.id) != H5T_STRING) return false;
  if (H5Tis_variable_str(ftype.id) > 0) {
    H5Handle mtype(H5Tcopy(H5T_C_S1), H5Tclose);
    H5Tset_size(mtype.id, H5T_VARIABLE);
    char* p = nullptr;
    if (H5Aread(attr.id, mtype.id, &p) < 0 || !p) return false;
    s = p;
    H5free_memory(p);
    return true;
  }
  const size_t n = H5Tget_size(ftype.id);
  std::string buf(n + 1, '\0');
  H5Handle mtype(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(mtype.id, n + 1);
  if (H5Aread(attr.id, mtype.id, buf.data()) < 0) return false;
  s = buf.c_str();
  return true;
}

struct AttrCollector {
  std::vector<std::string> names;
  static herr_t visit(hid_t, const char* name, const H5A_info_t*, void* op) {
    static_cast<AttrCollector*>(op)->names.emplace_back(name);
    return 0;
  }
};

const char* const kFixedDoubles[] = {"steady_since", "duration",       "holdup",
                                     "angle_deg",    "length",         "width",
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
  put_string(file, "chute_format", kFormatName);
  put_int(file, "chute_format_version", kFormatVersion);
  if (H5Lexists(file, "summary", H5P_DEFAULT) > 0) H5Ldelete(file, "summary", H5P_DEFAULT);
  H5Handle g(H5Gcreate2(file, "summary", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
  if (!g) throw RunError("cannot create /summary");
  put_string(g.id, "state", s.state);
  put_int(g.id, "steady", s.steady ? 1 : 0);
  put_string(g.id, "regime", s.regime);
  const double fixed[] = {s.steady_since, s.duration,       s.holdup,
                          s.angle_deg,    s.length,         s.width,
                          s.grain_friction, s.wall_friction, s.stiffness};
  for (size_t i = 0; i < std::size(kFixedDoubles); ++i) put_double(g.id, kFixedDoubles[i], fixed[i]);
  for (const auto& [k, v] : s.scalars) {
    put_double(g.id, k.c_str(), v.value);
    put_double(g.id, (k + "_stderr").c_str(), v.stderr_);
  }
  H5Handle p(H5Gcreate2(g.id, "profiles", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
  for (const auto& [k, v] : s.profiles) {
    hsize_t n = v.size();
    H5Handle space(H5Screate_simple(1, &n, nullptr), H5Sclose);
    H5Handle d(H5Dcreate2(p.id, k.c_str(), H5T_NATIVE_DOUBLE, space.id, H5P_DEFAULT, H5P_DEFAULT,
                          H5P_DEFAULT),
               H5Dclose);
    if (n) H5Dwrite(d.id, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
  }
}

void write_run_summary_file(const std::string& path, const RunSummary& s) {
  QuietHdf5 quiet;
  H5Handle f(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose);
  if (!f) throw InputError("cannot create run file '" + path + "'");
  write_run_summary(f.id, s);
}

RunSummary read_run_summary(const std::string& path) {
  QuietHdf5 quiet;
  if (H5Fis_hdf5(path.c_str()) <= 0)
    throw InputError("'" + path + "' is not a readable HDF5 file (missing, truncated or damaged)");
  H5Handle f(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  if (!f) throw InputError("'" + path + "' cannot be opened as HDF5 (truncated or damaged)");
  std::string fmt;
  if (!get_string(f.id, "chute_format", fmt) || fmt != kFormatName)
    throw InputError("'" + path + "' is not a chute run file (no chute_format = \"chute-run\")");
  double version = 0;
  if (!get_double(f.id, "chute_format_version", version))
    throw InputError("'" + path + "' has no chute_format_version");
  if (version > kFormatVersion)
    throw InputError("'" + path + "' has format version " + std::to_string(int(version)) +
                     ", newer than this chute reads (" + std::to_string(kFormatVersion) +
                     "); upgrade chute");
  if (H5Lexists(f.id, "summary", H5P_DEFAULT) <= 0)
    throw InputError("'" + path + "' has no /summary (the run has not written one yet)");
  H5Handle g(H5Gopen2(f.id, "summary", H5P_DEFAULT), H5Gclose);
  if (!g) throw InputError("'" + path + "': /summary cannot be opened (damaged file)");

  RunSummary s;
  s.path = path;
  get_string(g.id, "state", s.state);
  get_string(g.id, "regime", s.regime);
  double steady = 0;
  get_double(g.id, "steady", steady);
  s.steady = steady != 0;
  double* fixed[] = {&s.steady_since, &s.duration,       &s.holdup,
                     &s.angle_deg,    &s.length,         &s.width,
                     &s.grain_friction, &s.wall_friction, &s.stiffness};
  for (size_t i = 0; i < std::size(kFixedDoubles); ++i) get_double(g.id, kFixedDoubles[i], *fixed[i]);

  AttrCollector names;
  hsize_t idx = 0;
  H5Aiterate2(g.id, H5_INDEX_NAME, H5_ITER_INC, &idx, &AttrCollector::visit, &names);
  for (const auto& n : names.names) {
    bool fixed_name = n == "state" || n == "regime" || n == "steady";
    for (const char* k : kFixedDoubles) fixed_name = fixed_name || n == k;
    const std::string suffix = "_stderr";
    if (fixed_name || (n.size() > suffix.size() &&
                       n.compare(n.size() - suffix.size(), suffix.size(), suffix) == 0))
      continue;
    Scalar sc;
    get_double(g.id, n.c_str(), sc.value);
    get_double(g.id, (n + suffix).c_str(), sc.stderr_);
    s.scalars[n] = sc;
  }
  if (H5Lexists(g.id, "profiles", H5P_DEFAULT) > 0) {
    H5Handle p(H5Gopen2(g.id, "profiles", H5P_DEFAULT), H5Gclose);
    H5G_info_t info{};
    H5Gget_info(p.id, &info);
    for (hsize_t i = 0; i < info.nlinks; ++i) {
      char name[256];
      if (H5Lget_name_by_idx(p.id, ".", H5_INDEX_NAME, H5_ITER_INC, i, name, sizeof name,
                             H5P_DEFAULT) < 0)
        continue;
      H5Handle d(H5Dopen2(p.id, name, H5P_DEFAULT), H5Dclose);
      if (!d) continue;
      H5Handle space(H5Dget_space(d.id), H5Sclose);
      hssize_t n = H5Sget_simple_extent_npoints(space.id);
      std::vector<double> v(n > 0 ? size_t(n) : 0);
      if (n > 0 && H5Dread(d.id, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()) < 0)
        throw InputError("'" + path + "': profile '" + name + "' cannot be read (damaged file)");
      s.profiles[name] = std::move(v);
    }
  }
  return s;
}

} // namespace chute::runfile
