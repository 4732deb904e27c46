// HDF5 helpers of the diagnostics (see h5io.hpp).
#include "chute/dem/diagnostics/h5io.hpp"

#include <algorithm>

#include "chute/common/error.hpp"
#include "chute/dem/io/h5.hpp"

namespace chute::dem::diag::h5 {

bool exists(hid_t parent, const std::string& name) {
  return H5Lexists(parent, name.c_str(), H5P_DEFAULT) > 0;
}

Handle fresh_group(hid_t parent, const std::string& name) {
  if (exists(parent, name)) H5Ldelete(parent, name.c_str(), H5P_DEFAULT);
  Handle g(H5Gcreate2(parent, name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
  if (!g) throw RunError("cannot create HDF5 group " + name);
  return g;
}

Handle open_group(hid_t parent, const std::string& name) {
  if (!exists(parent, name)) throw InputError("HDF5 group " + name + " is missing");
  Handle g(H5Gopen2(parent, name.c_str(), H5P_DEFAULT), H5Gclose);
  if (!g) throw InputError("cannot open HDF5 group " + name);
  return g;
}

void write(hid_t parent, const std::string& name, const std::vector<double>& v, std::size_t rows,
           std::size_t cols) {
  if (exists(parent, name)) H5Ldelete(parent, name.c_str(), H5P_DEFAULT);
  hsize_t dims[2] = {rows ? rows : v.size(), cols};
  const int rank = rows ? 2 : 1;
  Handle space(H5Screate_simple(rank, dims, nullptr), H5Sclose);
  Handle plist(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
  if (rank == 2 && rows > 0 && cols > 0 && H5Zfilter_avail(H5Z_FILTER_DEFLATE) > 0) {
    hsize_t chunk[2] = {std::min<hsize_t>(rows, 64), std::min<hsize_t>(cols, 256)};
    H5Pset_chunk(plist.get(), 2, chunk);
    H5Pset_deflate(plist.get(), 4);
  }
  Handle ds(H5Dcreate2(parent, name.c_str(), H5T_NATIVE_DOUBLE, space.get(), H5P_DEFAULT,
                       plist.get(), H5P_DEFAULT),
            H5Dclose);
  if (!ds) throw RunError("cannot create HDF5 dataset " + name);
  if (!v.empty() && H5Dwrite(ds.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()) < 0)
    throw RunError("cannot write HDF5 dataset " + name);
}

void write_compact(hid_t parent, const std::string& name, const std::vector<double>& v,
                   int deflate) {
  std::vector<float> f(v.size());
  for (std::size_t i = 0; i < v.size(); ++i) {
    f[i] = static_cast<float>(v[i]);
    if (!(static_cast<double>(f[i]) == v[i])) return write(parent, name, v); // NaN too
  }
  if (exists(parent, name)) H5Ldelete(parent, name.c_str(), H5P_DEFAULT);
  const hsize_t dims[1] = {v.size()};
  Handle space(H5Screate_simple(1, dims, nullptr), H5Sclose);
  Handle plist(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
  if (deflate > 0 && !v.empty() && H5Zfilter_avail(H5Z_FILTER_DEFLATE) > 0) {
    const hsize_t chunk[1] = {std::min<hsize_t>(v.size(), 1 << 16)};
    H5Pset_chunk(plist.get(), 1, chunk);
    H5Pset_shuffle(plist.get());
    H5Pset_deflate(plist.get(), static_cast<unsigned>(deflate));
  }
  Handle ds(H5Dcreate2(parent, name.c_str(), H5T_IEEE_F32LE, space.get(), H5P_DEFAULT,
                       plist.get(), H5P_DEFAULT),
            H5Dclose);
  if (!ds) throw RunError("cannot create HDF5 dataset " + name);
  if (!f.empty() && H5Dwrite(ds.get(), H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, f.data()) < 0)
    throw RunError("cannot write HDF5 dataset " + name);
}

std::vector<double> read(hid_t parent, const std::string& name) {
  // The run file's reader: type class, shape and size checked, errors name file and dataset.
  return ::chute::dem::h5::read<double>(parent, name);
}

std::vector<std::string> list(hid_t group) {
  std::vector<std::string> out;
  H5G_info_t info;
  if (H5Gget_info(group, &info) < 0) return out;
  for (hsize_t i = 0; i < info.nlinks; ++i) {
    const ssize_t len = H5Lget_name_by_idx(group, ".", H5_INDEX_NAME, H5_ITER_INC, i, nullptr, 0, H5P_DEFAULT);
    std::string s(static_cast<std::size_t>(len), '\0');
    H5Lget_name_by_idx(group, ".", H5_INDEX_NAME, H5_ITER_INC, i, s.data(), len + 1, H5P_DEFAULT);
    out.push_back(s);
  }
  return out;
}

namespace {
void scalar_attr(hid_t obj, const std::string& name, hid_t type, const void* v) {
  if (H5Aexists(obj, name.c_str()) > 0) H5Adelete(obj, name.c_str());
  Handle space(H5Screate(H5S_SCALAR), H5Sclose);
  Handle a(H5Acreate2(obj, name.c_str(), type, space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  if (!a || H5Awrite(a.get(), type, v) < 0) throw RunError("cannot write HDF5 attribute " + name);
}
} // namespace

void attr(hid_t obj, const std::string& name, double v) { scalar_attr(obj, name, H5T_NATIVE_DOUBLE, &v); }
void attr(hid_t obj, const std::string& name, long long v) { scalar_attr(obj, name, H5T_NATIVE_LLONG, &v); }
void attr(hid_t obj, const std::string& name, const std::string& v) {
  Handle type(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(type.get(), std::max<std::size_t>(1, v.size()));
  H5Tset_strpad(type.get(), H5T_STR_NULLTERM);
  std::string padded = v;
  padded.resize(std::max<std::size_t>(1, v.size()), '\0');
  scalar_attr(obj, name, type.get(), padded.data());
}

double attr_double(hid_t obj, const std::string& name) {
  double v = 0;
  if (!::chute::dem::h5::read_attr(obj, name.c_str(), v))
    throw InputError("HDF5 attribute " + name + " is missing");
  return v;
}

long long attr_ll(hid_t obj, const std::string& name) {
  long long v = 0;
  if (!::chute::dem::h5::read_attr(obj, name.c_str(), v))
    throw InputError("HDF5 attribute " + name + " is missing");
  return v;
}

} // namespace chute::dem::diag::h5
