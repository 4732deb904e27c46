#pragma once
// Cross-section fields of known local rheology, written as a run file in the engine's layout
// (docs/diagnostics.md, "HDF5 layout of the diagnostics"): /summary, /fields with attributes
// dy, dz, width, periodic_y, cell centres y, z (float64), and [n_z][n_y] maps, chunked and
// deflated as the engine writes them, float32 where an export narrowed them.
#include <hdf5.h>

#include <cmath>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "chute/calibration/rheology.hpp"
#include "chute/runfile/summary.hpp"

namespace chute::calibration::testing {

struct FieldsFile {
  std::size_t n_y = 40, n_z = 48;
  double dy = 0.5, dz = 0.25;
  double cg_width = 0.5; ///< attribute cg_width (the calibration warns below D/4)
  bool periodic_y = false;
  std::map<std::string, std::vector<double>> maps;
  std::set<std::string> float32; ///< maps stored as 32-bit floats
  std::string dropped;           ///< attribute dropped_fields (an export's record)
  double width() const { return dy * static_cast<double>(n_y); }
  double y(std::size_t j) const { return (static_cast<double>(j) + 0.5) * dy; }
  double z(std::size_t k) const { return (static_cast<double>(k) + 0.5) * dz; }
};

/// A steady run's summary (the calibration reads steadiness from it).
inline runfile::RunSummary fields_summary(const std::string& path, double width) {
  runfile::RunSummary s;
  s.path = path;
  s.state = "steady";
  s.steady = true;
  s.regime = "SR";
  s.steady_since = 100;
  s.duration = 200;
  s.holdup = 6;
  s.angle_deg = 25;
  s.length = 20;
  s.width = width;
  s.width_recorded = true;
  s.scalars["V_L"] = {1.0, 0.01};
  return s;
}

inline void put_map(hid_t g, const std::string& name, const std::vector<double>& v,
                    std::size_t rows, std::size_t cols, bool narrow) {
  hsize_t dims[2] = {rows, cols},
          chunk[2] = {std::min<hsize_t>(rows, 64), std::min<hsize_t>(cols, 256)};
  const hid_t space = H5Screate_simple(2, dims, nullptr);
  const hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
  H5Pset_chunk(dcpl, 2, chunk);
  H5Pset_shuffle(dcpl);
  H5Pset_deflate(dcpl, 4);
  const hid_t type = narrow ? H5T_NATIVE_FLOAT : H5T_NATIVE_DOUBLE;
  const hid_t d = H5Dcreate2(g, name.c_str(), type, space, H5P_DEFAULT, dcpl, H5P_DEFAULT);
  if (narrow) {
    std::vector<float> f(v.begin(), v.end());
    H5Dwrite(d, H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, f.data());
  } else {
    H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
  }
  H5Dclose(d);
  H5Pclose(dcpl);
  H5Sclose(space);
}

inline void put_1d(hid_t g, const char* name, const std::vector<double>& v) {
  hsize_t n = v.size();
  const hid_t space = H5Screate_simple(1, &n, nullptr);
  const hid_t d =
      H5Dcreate2(g, name, H5T_NATIVE_DOUBLE, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
  H5Dclose(d);
  H5Sclose(space);
}

inline void put_attr(hid_t obj, const char* name, double v) {
  const hid_t s = H5Screate(H5S_SCALAR);
  const hid_t a = H5Acreate2(obj, name, H5T_NATIVE_DOUBLE, s, H5P_DEFAULT, H5P_DEFAULT);
  H5Awrite(a, H5T_NATIVE_DOUBLE, &v);
  H5Aclose(a);
  H5Sclose(s);
}

inline void put_attr(hid_t obj, const char* name, long long v) {
  const hid_t s = H5Screate(H5S_SCALAR);
  const hid_t a = H5Acreate2(obj, name, H5T_NATIVE_LLONG, s, H5P_DEFAULT, H5P_DEFAULT);
  H5Awrite(a, H5T_NATIVE_LLONG, &v);
  H5Aclose(a);
  H5Sclose(s);
}

inline void put_attr(hid_t obj, const char* name, const std::string& v) {
  const hid_t t = H5Tcopy(H5T_C_S1);
  H5Tset_size(t, v.size() + 1);
  const hid_t s = H5Screate(H5S_SCALAR);
  const hid_t a = H5Acreate2(obj, name, t, s, H5P_DEFAULT, H5P_DEFAULT);
  H5Awrite(a, t, v.c_str());
  H5Aclose(a);
  H5Sclose(s);
  H5Tclose(t);
}

/// Writes the run file: its summary, then /fields. `skip_attr` leaves one grid attribute out.
inline void write_fields_file(const std::string& path, const FieldsFile& f,
                              const std::string& skip_attr = "") {
  runfile::write_run_summary_file(path, fields_summary(path, f.width()));
  const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  const hid_t g = H5Gcreate2(file, "fields", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  put_attr(g, "samples", 100LL);
  put_attr(g, "kernel", std::string("gaussian"));
  put_attr(g, "cg_width", f.cg_width);
  put_attr(g, "cg_cutoff", 3.0);
  if (skip_attr != "dy") put_attr(g, "dy", f.dy);
  if (skip_attr != "dz") put_attr(g, "dz", f.dz);
  put_attr(g, "length", 20.0);
  if (skip_attr != "width") put_attr(g, "width", f.width());
  put_attr(g, "periodic_y", static_cast<long long>(f.periodic_y));
  put_attr(g, "layout",
           std::string("2-D datasets are [z][y]: rows z (n_z), columns y (n_y), cell centres"));
  if (!f.dropped.empty()) put_attr(g, "dropped_fields", f.dropped);
  std::vector<double> y(f.n_y), z(f.n_z);
  for (std::size_t j = 0; j < f.n_y; ++j) y[j] = f.y(j);
  for (std::size_t k = 0; k < f.n_z; ++k) z[k] = f.z(k);
  put_1d(g, "y", y);
  put_1d(g, "z", z);
  for (const auto& [name, v] : f.maps) {
    const std::size_t cols = v.size() == f.n_y * f.n_z ? f.n_y : v.size() / f.n_z;
    put_map(g, name, v, v.size() / cols, cols, f.float32.count(name) > 0);
  }
  H5Gclose(g);
  H5Fclose(file);
}

/// Known truth: mu(I) = mu_s + (mu_2 - mu_s)/(1 + I0/I), phi = phi_max - b I.
struct RheologyTruth {
  double mu_s = 0.30, mu_2 = 0.70, i0 = 0.15;
  double phi_max = 0.62, b = 0.30;
  double mu(double i) const { return mu_s + (mu_2 - mu_s) / (1.0 + i0 / i); }
};

/// A sheared layer of height h = 10 in a channel of width W = n_y dy: vx = g(z) w(y) with
/// g = a z + c z^2 and w = 1 - alpha (2y/W - 1)^2 (both quadratic, so central differences are
/// exact), vy = vz = 0; a hydrostatic pressure p = 0.2 + rho_s 0.58 cos(25 deg) (h - z); the
/// stress coaxial with D and of magnitude tau = mu(I) p: sigma = p 1 - 2 (tau / gamma) D in the
/// compression-positive convention, plus an antisymmetric xz part the reader must average away;
/// phi = phi_max - b I, a dilute cap (phi 0.1) up to z = 10.5 and nothing above.
inline FieldsFile sheared_layer(const RheologyTruth& t, bool float32 = true) {
  FieldsFile f;
  const double h = 10.0, a = 0.05, c = 0.02, alpha = 0.3, W = f.width();
  const double nan = std::nan("");
  for (const char* n : {"phi", "vx", "vy", "vz", "stress_xx", "stress_yy", "stress_zz", "stress_xy",
                        "stress_xz", "stress_yz", "stress_yx", "stress_zx", "stress_zy"}) {
    f.maps[n].assign(f.n_y * f.n_z, 0.0);
    if (float32) f.float32.insert(n);
  }
  for (std::size_t k = 0; k < f.n_z; ++k)
    for (std::size_t j = 0; j < f.n_y; ++j) {
      const std::size_t q = k * f.n_y + j;
      const double y = f.y(j), z = f.z(k);
      if (z > h + 0.5) {
        for (const char* n : {"vx", "vy", "vz"}) f.maps[n][q] = nan; // no grain seen
        continue;
      }
      const double s = 2.0 * y / W - 1.0, w = 1.0 - alpha * s * s, dw = -alpha * 4.0 * s / W;
      const double gz = a * z + c * z * z, dg = a + 2.0 * c * z;
      const double vx_y = gz * dw, vx_z = dg * w;
      const double gamma = std::sqrt(vx_y * vx_y + vx_z * vx_z);
      const double p = 0.2 + kGrainDensity * 0.58 * std::cos(25.0 * std::numbers::pi / 180.0) *
                                 std::max(0.0, h - z);
      const double in = gamma / std::sqrt(p / kGrainDensity);
      const double tau = t.mu(in) * p, eta = tau / gamma; // sigma' = -2 eta D, tau = eta gamma
      f.maps["phi"][q] = z > h ? 0.1 : t.phi_max - t.b * in;
      f.maps["vx"][q] = gz * w;
      for (const char* n : {"stress_xx", "stress_yy", "stress_zz"}) f.maps[n][q] = p;
      f.maps["stress_xy"][q] = f.maps["stress_yx"][q] = -eta * vx_y;
      f.maps["stress_xz"][q] = -eta * vx_z + 0.1 * p; // asymmetric contact stress
      f.maps["stress_zx"][q] = -eta * vx_z - 0.1 * p;
    }
  return f;
}

} // namespace chute::calibration::testing
