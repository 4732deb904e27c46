// RAII helpers over the HDF5 C API (see chute/dem/io/h5.hpp).
#include "chute/dem/io/h5.hpp"

#include <algorithm>
#include <numeric>

#include "chute/common/error.hpp"

namespace chute::dem::h5 {

Quiet::Quiet() noexcept {
  H5Eget_auto2(H5E_DEFAULT, &func_, &data_);
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
}
Quiet::~Quiet() {
  H5Eset_auto2(H5E_DEFAULT, func_, data_);
}

template <>
hid_t native_type<double>() {
  return H5T_NATIVE_DOUBLE;
}
template <>
hid_t native_type<std::int64_t>() {
  return H5T_NATIVE_INT64;
}
template <>
hid_t native_type<std::uint64_t>() {
  return H5T_NATIVE_UINT64;
}
template <>
hid_t native_type<std::int32_t>() {
  return H5T_NATIVE_INT32;
}
template <>
hid_t native_type<std::uint32_t>() {
  return H5T_NATIVE_UINT32;
}

Handle create_file(const std::string& path) {
  // Latest-format objects are not needed; the default (1.8-compatible) keeps h5py and
  // ParaView of any age able to read the file.
  Handle f(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose);
  if (!f) throw RunError("cannot create '" + path + "' (directory missing or not writable?)");
  return f;
}

Handle open_file(const std::string& path, bool writable) {
  if (H5Fis_hdf5(path.c_str()) <= 0)
    throw InputError("'" + path + "' is not a readable HDF5 file (missing, truncated or damaged)");
  Handle f(H5Fopen(path.c_str(), writable ? H5F_ACC_RDWR : H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  if (!f) throw InputError("'" + path + "' cannot be opened as HDF5 (truncated or damaged)");
  return f;
}

Handle create_group(hid_t parent, const std::string& name) {
  Handle lcpl(H5Pcreate(H5P_LINK_CREATE), H5Pclose);
  H5Pset_create_intermediate_group(lcpl.id(), 1);
  Handle g(H5Gcreate2(parent, name.c_str(), lcpl.id(), H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
  if (!g) throw RunError("cannot create HDF5 group '" + name + "'");
  return g;
}

Handle open_group(hid_t parent, const std::string& name) {
  if (!exists(parent, name)) throw InputError("the file has no group '" + name + "'");
  Handle g(H5Gopen2(parent, name.c_str(), H5P_DEFAULT), H5Gclose);
  if (!g) throw InputError("group '" + name + "' cannot be opened (damaged file)");
  return g;
}

bool exists(hid_t parent, const std::string& path) {
  // H5Lexists needs every intermediate link to exist: walk the path.
  std::size_t pos = 0;
  while (pos <= path.size()) {
    const std::size_t next = path.find('/', pos);
    const std::string prefix = path.substr(0, next);
    if (!prefix.empty() && H5Lexists(parent, prefix.c_str(), H5P_DEFAULT) <= 0) return false;
    if (next == std::string::npos) break;
    pos = next + 1;
  }
  return true;
}

namespace {
Handle fresh_attr(hid_t obj, const char* name, hid_t type, hid_t space) {
  if (H5Aexists(obj, name) > 0) H5Adelete(obj, name);
  Handle a(H5Acreate2(obj, name, type, space, H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  if (!a) throw RunError(std::string("cannot create HDF5 attribute '") + name + "'");
  return a;
}
Handle string_type(std::size_t n) {
  Handle t(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(t.id(), std::max<std::size_t>(n, 1));
  H5Tset_strpad(t.id(), H5T_STR_NULLTERM);
  return t;
}
} // namespace

void attr(hid_t obj, const char* name, double v) {
  Handle s(H5Screate(H5S_SCALAR), H5Sclose);
  Handle a = fresh_attr(obj, name, H5T_NATIVE_DOUBLE, s.id());
  H5Awrite(a.id(), H5T_NATIVE_DOUBLE, &v);
}

void attr(hid_t obj, const char* name, long long v) {
  Handle s(H5Screate(H5S_SCALAR), H5Sclose);
  Handle a = fresh_attr(obj, name, H5T_NATIVE_LLONG, s.id());
  H5Awrite(a.id(), H5T_NATIVE_LLONG, &v);
}

void attr(hid_t obj, const char* name, const std::string& str) {
  Handle t = string_type(str.size() + 1);
  Handle s(H5Screate(H5S_SCALAR), H5Sclose);
  Handle a = fresh_attr(obj, name, t.id(), s.id());
  std::string buf = str;
  buf.push_back('\0');
  H5Awrite(a.id(), t.id(), buf.data());
}

void attr(hid_t obj, const char* name, const std::vector<double>& v) {
  hsize_t n = v.size();
  Handle s(H5Screate_simple(1, &n, nullptr), H5Sclose);
  Handle a = fresh_attr(obj, name, H5T_NATIVE_DOUBLE, s.id());
  if (n) H5Awrite(a.id(), H5T_NATIVE_DOUBLE, v.data());
}

void attr(hid_t obj, const char* name, const std::vector<std::string>& v) {
  std::size_t len = 1;
  for (const auto& s : v) len = std::max(len, s.size() + 1);
  Handle t = string_type(len);
  hsize_t n = v.size();
  Handle s(H5Screate_simple(1, &n, nullptr), H5Sclose);
  Handle a = fresh_attr(obj, name, t.id(), s.id());
  std::vector<char> buf(len * v.size(), '\0');
  for (std::size_t i = 0; i < v.size(); ++i)
    std::copy(v[i].begin(), v[i].end(), buf.begin() + i * len);
  if (n) H5Awrite(a.id(), t.id(), buf.data());
}

bool read_attr(hid_t obj, const char* name, double& v) {
  if (H5Aexists(obj, name) <= 0) return false;
  Handle a(H5Aopen(obj, name, H5P_DEFAULT), H5Aclose);
  return a && H5Aread(a.id(), H5T_NATIVE_DOUBLE, &v) >= 0;
}

bool read_attr(hid_t obj, const char* name, long long& v) {
  if (H5Aexists(obj, name) <= 0) return false;
  Handle a(H5Aopen(obj, name, H5P_DEFAULT), H5Aclose);
  return a && H5Aread(a.id(), H5T_NATIVE_LLONG, &v) >= 0;
}

bool read_attr(hid_t obj, const char* name, std::string& out) {
  if (H5Aexists(obj, name) <= 0) return false;
  Handle a(H5Aopen(obj, name, H5P_DEFAULT), H5Aclose);
  if (!a) return false;
  Handle ft(H5Aget_type(a.id()), H5Tclose);
  if (H5Tget_class(ft.id()) != H5T_STRING) return false;
  if (H5Tis_variable_str(ft.id()) > 0) {
    Handle mt(H5Tcopy(H5T_C_S1), H5Tclose);
    H5Tset_size(mt.id(), H5T_VARIABLE);
    char* p = nullptr;
    if (H5Aread(a.id(), mt.id(), &p) < 0 || !p) return false;
    out = p;
    H5free_memory(p);
    return true;
  }
  const std::size_t n = H5Tget_size(ft.id());
  std::string buf(n + 1, '\0');
  Handle mt = string_type(n + 1);
  if (H5Aread(a.id(), mt.id(), buf.data()) < 0) return false;
  out = buf.c_str();
  return true;
}

template <class T>
void write(hid_t parent, const std::string& name, const T* data, const std::vector<hsize_t>& dims) {
  if (H5Lexists(parent, name.c_str(), H5P_DEFAULT) > 0)
    H5Ldelete(parent, name.c_str(), H5P_DEFAULT);
  Handle s(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), H5Sclose);
  Handle d(H5Dcreate2(parent, name.c_str(), native_type<T>(), s.id(), H5P_DEFAULT, H5P_DEFAULT,
                      H5P_DEFAULT),
           H5Dclose);
  if (!d) throw RunError("cannot create HDF5 dataset '" + name + "'");
  const hsize_t n = std::accumulate(dims.begin(), dims.end(), hsize_t{1}, std::multiplies<>());
  if (n > 0 && H5Dwrite(d.id(), native_type<T>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, data) < 0)
    throw RunError("cannot write HDF5 dataset '" + name + "' (disk full?)");
}

void write_text(hid_t parent, const std::string& name, const std::string& text) {
  if (H5Lexists(parent, name.c_str(), H5P_DEFAULT) > 0)
    H5Ldelete(parent, name.c_str(), H5P_DEFAULT);
  Handle t = string_type(text.size() + 1);
  Handle s(H5Screate(H5S_SCALAR), H5Sclose);
  Handle d(H5Dcreate2(parent, name.c_str(), t.id(), s.id(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
           H5Dclose);
  if (!d) throw RunError("cannot create HDF5 dataset '" + name + "'");
  std::string buf = text;
  buf.push_back('\0');
  H5Dwrite(d.id(), t.id(), H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data());
}

std::string read_text(hid_t parent, const std::string& name) {
  if (!exists(parent, name)) throw InputError("the file has no dataset '" + name + "'");
  Handle d(H5Dopen2(parent, name.c_str(), H5P_DEFAULT), H5Dclose);
  if (!d) throw InputError("dataset '" + name + "' cannot be opened (damaged file)");
  Handle ft(H5Dget_type(d.id()), H5Tclose);
  if (H5Tget_class(ft.id()) != H5T_STRING || H5Tis_variable_str(ft.id()) > 0)
    throw InputError("dataset '" + name + "' is not a fixed-length string");
  const std::size_t n = H5Tget_size(ft.id());
  std::string buf(n + 1, '\0');
  Handle mt = string_type(n + 1);
  if (H5Dread(d.id(), mt.id(), H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data()) < 0)
    throw InputError("dataset '" + name + "' cannot be read (damaged file)");
  return buf.c_str();
}

template <class T>
std::vector<T> read(hid_t parent, const std::string& name, std::vector<hsize_t>* dims_out) {
  if (!exists(parent, name)) throw InputError("the file has no dataset '" + name + "'");
  Handle d(H5Dopen2(parent, name.c_str(), H5P_DEFAULT), H5Dclose);
  if (!d) throw InputError("dataset '" + name + "' cannot be opened (damaged file)");
  Handle s(H5Dget_space(d.id()), H5Sclose);
  const int rank = H5Sget_simple_extent_ndims(s.id());
  if (rank < 0) throw InputError("dataset '" + name + "' has no readable shape (damaged file)");
  std::vector<hsize_t> dims(static_cast<std::size_t>(rank));
  H5Sget_simple_extent_dims(s.id(), dims.data(), nullptr);
  const hsize_t n = std::accumulate(dims.begin(), dims.end(), hsize_t{1}, std::multiplies<>());
  std::vector<T> out(n);
  if (n > 0 && H5Dread(d.id(), native_type<T>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()) < 0)
    throw InputError("dataset '" + name + "' cannot be read (damaged file)");
  if (dims_out) *dims_out = dims;
  return out;
}

template <class T>
void append(hid_t parent, const std::string& name, const T* data, std::size_t rows,
            const std::vector<hsize_t>& row_dims) {
  std::vector<hsize_t> dims{0};
  dims.insert(dims.end(), row_dims.begin(), row_dims.end());
  const int rank = static_cast<int>(dims.size());
  Handle d;
  if (H5Lexists(parent, name.c_str(), H5P_DEFAULT) <= 0) {
    std::vector<hsize_t> maxd = dims, chunk = dims;
    maxd[0] = H5S_UNLIMITED;
    // Chunks of ~64 KiB or one row, whichever is larger: a snapshot row is one chunk.
    hsize_t row =
        std::accumulate(row_dims.begin(), row_dims.end(), hsize_t{1}, std::multiplies<>());
    chunk[0] = std::max<hsize_t>(1, 8192 / std::max<hsize_t>(row, 1));
    for (std::size_t k = 1; k < chunk.size(); ++k) chunk[k] = std::max<hsize_t>(chunk[k], 1);
    Handle s(H5Screate_simple(rank, dims.data(), maxd.data()), H5Sclose);
    Handle dcpl(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
    H5Pset_chunk(dcpl.id(), rank, chunk.data());
    d = Handle(H5Dcreate2(parent, name.c_str(), native_type<T>(), s.id(), H5P_DEFAULT, dcpl.id(),
                          H5P_DEFAULT),
               H5Dclose);
  } else {
    d = Handle(H5Dopen2(parent, name.c_str(), H5P_DEFAULT), H5Dclose);
  }
  if (!d) throw RunError("cannot create or open HDF5 dataset '" + name + "'");
  if (rows == 0) return;
  Handle s0(H5Dget_space(d.id()), H5Sclose);
  std::vector<hsize_t> cur(static_cast<std::size_t>(rank));
  if (H5Sget_simple_extent_ndims(s0.id()) != rank)
    throw RunError("dataset '" + name + "' has the wrong rank");
  H5Sget_simple_extent_dims(s0.id(), cur.data(), nullptr);
  std::vector<hsize_t> grown = cur;
  grown[0] += rows;
  if (H5Dset_extent(d.id(), grown.data()) < 0)
    throw RunError("cannot extend dataset '" + name + "'");
  Handle fs(H5Dget_space(d.id()), H5Sclose);
  std::vector<hsize_t> start(static_cast<std::size_t>(rank), 0), count = grown;
  start[0] = cur[0];
  count[0] = rows;
  H5Sselect_hyperslab(fs.id(), H5S_SELECT_SET, start.data(), nullptr, count.data(), nullptr);
  Handle ms(H5Screate_simple(rank, count.data(), nullptr), H5Sclose);
  if (H5Dwrite(d.id(), native_type<T>(), ms.id(), fs.id(), H5P_DEFAULT, data) < 0)
    throw RunError("cannot write HDF5 dataset '" + name + "' (disk full?)");
}

#define CHUTE_H5_INSTANTIATE(T)                                                                    \
  template void write<T>(hid_t, const std::string&, const T*, const std::vector<hsize_t>&);        \
  template std::vector<T> read<T>(hid_t, const std::string&, std::vector<hsize_t>*);               \
  template void append<T>(hid_t, const std::string&, const T*, std::size_t,                        \
                          const std::vector<hsize_t>&);
CHUTE_H5_INSTANTIATE(double)
CHUTE_H5_INSTANTIATE(std::int64_t)
CHUTE_H5_INSTANTIATE(std::uint64_t)
CHUTE_H5_INSTANTIATE(std::int32_t)
CHUTE_H5_INSTANTIATE(std::uint32_t)
#undef CHUTE_H5_INSTANTIATE

} // namespace chute::dem::h5
