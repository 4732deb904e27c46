// RAII helpers over the HDF5 C API (see chute/dem/io/h5.hpp).
#include "chute/dem/io/h5.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <type_traits>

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

namespace {
/// The file an object lives in, for messages ("?" when HDF5 cannot say).
std::string file_name(hid_t obj) {
  const ssize_t n = H5Fget_name(obj, nullptr, 0);
  if (n <= 0) return "?";
  std::string s(static_cast<std::size_t>(n), '\0');
  H5Fget_name(obj, s.data(), static_cast<std::size_t>(n) + 1);
  return s;
}

/// "/summary/duration" for attribute or link `name` of `obj`.
std::string object_path(hid_t obj, const std::string& name) {
  const ssize_t n = H5Iget_name(obj, nullptr, 0);
  std::string base;
  if (n > 0) {
    base.assign(static_cast<std::size_t>(n), '\0');
    H5Iget_name(obj, base.data(), static_cast<std::size_t>(n) + 1);
  }
  if (!name.empty() && name[0] == '/') return name;
  if (base.empty() || base == "/") return "/" + name;
  return base + "/" + name;
}

std::string where(hid_t obj, const char* kind, const std::string& name) {
  return "'" + file_name(obj) + "': " + kind + " '" + object_path(obj, name) + "'";
}

std::string describe_type(hid_t t) {
  const std::string bytes = std::to_string(H5Tget_size(t)) + "-byte ";
  switch (H5Tget_class(t)) {
  case H5T_INTEGER:
    return "a " + bytes + "integer";
  case H5T_FLOAT:
    return "a " + bytes + "float";
  case H5T_STRING:
    return "a string";
  case H5T_COMPOUND:
    return "a compound";
  case H5T_ENUM:
    return "an enum";
  case H5T_ARRAY:
    return "an array type";
  case H5T_VLEN:
    return "a variable-length sequence";
  case H5T_REFERENCE:
    return "a reference";
  case H5T_OPAQUE:
    return "an opaque type";
  case H5T_BITFIELD:
    return "a bitfield";
  default:
    return "an unreadable type";
  }
}

std::string describe_space(hid_t s) {
  switch (H5Sget_simple_extent_type(s)) {
  case H5S_SCALAR:
    return "a scalar";
  case H5S_NULL:
    return "an empty (null) dataspace";
  case H5S_SIMPLE: {
    const int rank = H5Sget_simple_extent_ndims(s);
    if (rank < 0 || rank > H5S_MAX_RANK) return "an unreadable shape";
    std::vector<hsize_t> dims(static_cast<std::size_t>(rank));
    H5Sget_simple_extent_dims(s, dims.data(), nullptr);
    std::string out = "an array of shape ";
    for (std::size_t k = 0; k < dims.size(); ++k) out += (k ? " x " : "") + std::to_string(dims[k]);
    return out;
  }
  default:
    return "an unreadable dataspace";
  }
}

/// One value: a scalar dataspace, or a simple one holding exactly one element.
bool holds_one(hid_t s) {
  const H5S_class_t c = H5Sget_simple_extent_type(s);
  return c == H5S_SCALAR || (c == H5S_SIMPLE && H5Sget_simple_extent_npoints(s) == 1);
}

/// Fixed-length strings longer than this are refused (a damaged size field, not a label).
constexpr std::size_t kMaxStringBytes = std::size_t{1} << 26;

enum class Want { number, integer, text };

/// Opens attribute `name` of `obj` and checks that it holds one value of the wanted kind:
/// a number (float or integer), an integer, or a string. False when absent; InputError naming
/// the file, the attribute, what was expected and what it holds otherwise.
bool open_scalar_attr(hid_t obj, const char* name, Want want, Handle& a, Handle& type) {
  if (H5Aexists(obj, name) <= 0) return false;
  a = Handle(H5Aopen(obj, name, H5P_DEFAULT), H5Aclose);
  if (!a) throw InputError(where(obj, "attribute", name) + " cannot be opened (damaged file)");
  type = Handle(H5Aget_type(a.id()), H5Tclose);
  Handle space(H5Aget_space(a.id()), H5Sclose);
  const char* expected = want == Want::text      ? "one string"
                         : want == Want::integer ? "one integer"
                                                 : "one number (a float or integer scalar)";
  if (!type || !space)
    throw InputError(where(obj, "attribute", name) + " has no readable type or shape (damaged " +
                     "file); expected " + expected);
  const H5T_class_t c = H5Tget_class(type.id());
  const bool type_ok = want == Want::text ? c == H5T_STRING : c == H5T_FLOAT || c == H5T_INTEGER;
  if (!type_ok || !holds_one(space.id()))
    throw InputError(where(obj, "attribute", name) + " is " + describe_type(type.id()) + ", " +
                     describe_space(space.id()) + "; expected " + expected);
  return true;
}

std::string read_failed(hid_t obj, const char* kind, const std::string& name) {
  return where(obj, kind, name) + " cannot be read (damaged file)";
}
} // namespace

bool read_attr(hid_t obj, const char* name, double& v) {
  Handle a, type;
  if (!open_scalar_attr(obj, name, Want::number, a, type)) return false;
  if (H5Aread(a.id(), H5T_NATIVE_DOUBLE, &v) < 0)
    throw InputError(read_failed(obj, "attribute", name));
  return true;
}

bool read_attr(hid_t obj, const char* name, long long& v) {
  Handle a, type;
  if (!open_scalar_attr(obj, name, Want::number, a, type)) return false;
  if (H5Tget_class(type.id()) == H5T_INTEGER) {
    if (H5Aread(a.id(), H5T_NATIVE_LLONG, &v) < 0)
      throw InputError(read_failed(obj, "attribute", name));
    return true;
  }
  // A float that holds an integer (another tool's writer) is taken; a fraction is refused.
  double d = 0;
  if (H5Aread(a.id(), H5T_NATIVE_DOUBLE, &d) < 0)
    throw InputError(read_failed(obj, "attribute", name));
  if (!(d == std::floor(d) && std::fabs(d) < 9.2e18))
    throw InputError(where(obj, "attribute", name) + " = " + std::to_string(d) +
                     " is not an integer; expected one integer");
  v = static_cast<long long>(d);
  return true;
}

bool read_attr(hid_t obj, const char* name, std::string& out) {
  Handle a, type;
  if (!open_scalar_attr(obj, name, Want::text, a, type)) return false;
  if (H5Tis_variable_str(type.id()) > 0) {
    Handle mt(H5Tcopy(H5T_C_S1), H5Tclose);
    H5Tset_size(mt.id(), H5T_VARIABLE);
    char* p = nullptr;
    if (H5Aread(a.id(), mt.id(), &p) < 0) throw InputError(read_failed(obj, "attribute", name));
    out = p ? p : "";
    if (p) H5free_memory(p);
    return true;
  }
  const std::size_t n = H5Tget_size(type.id());
  if (n == 0 || n > kMaxStringBytes)
    throw InputError(where(obj, "attribute", name) + " declares a string of " + std::to_string(n) +
                     " bytes; expected 1 to " + std::to_string(kMaxStringBytes));
  std::string buf(n + 1, '\0');
  Handle mt = string_type(n + 1);
  if (H5Aread(a.id(), mt.id(), buf.data()) < 0)
    throw InputError(read_failed(obj, "attribute", name));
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

namespace {
/// Opens dataset `name` of `parent`, InputError naming the file and the dataset when it is
/// absent, not a dataset, or damaged.
Handle open_dataset(hid_t parent, const std::string& name) {
  if (!exists(parent, name))
    throw InputError("'" + file_name(parent) + "' has no dataset '" + object_path(parent, name) +
                     "'");
  {
    Handle o(H5Oopen(parent, name.c_str(), H5P_DEFAULT), H5Oclose);
    if (!o) throw InputError(where(parent, "object", name) + " cannot be opened (damaged file)");
    if (H5Iget_type(o.id()) != H5I_DATASET)
      throw InputError(where(parent, "object", name) + " is not a dataset; expected a dataset");
  }
  Handle d(H5Dopen2(parent, name.c_str(), H5P_DEFAULT), H5Dclose);
  if (!d) throw InputError(where(parent, "dataset", name) + " cannot be opened (damaged file)");
  return d;
}
} // namespace

std::string read_text(hid_t parent, const std::string& name) {
  Handle d = open_dataset(parent, name);
  Handle ft(H5Dget_type(d.id()), H5Tclose);
  Handle s(H5Dget_space(d.id()), H5Sclose);
  if (!ft || !s || H5Tget_class(ft.id()) != H5T_STRING || H5Tis_variable_str(ft.id()) > 0 ||
      !holds_one(s.id()))
    throw InputError(where(parent, "dataset", name) + " is " +
                     (ft ? describe_type(ft.id()) : std::string("of no readable type")) + ", " +
                     (s ? describe_space(s.id()) : std::string("of no readable shape")) +
                     "; expected one fixed-length string");
  const std::size_t n = H5Tget_size(ft.id());
  if (n == 0 || n > kMaxStringBytes)
    throw InputError(where(parent, "dataset", name) + " declares a string of " + std::to_string(n) +
                     " bytes; expected 1 to " + std::to_string(kMaxStringBytes));
  std::string buf(n + 1, '\0');
  Handle mt = string_type(n + 1);
  if (H5Dread(d.id(), mt.id(), H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data()) < 0)
    throw InputError(read_failed(parent, "dataset", name));
  return buf.c_str();
}

void check_fits_in_file(hid_t obj, hsize_t count, hsize_t element_bytes, const std::string& what) {
  if (count == 0) return;
  hsize_t bytes = 0;
  const bool overflow = __builtin_mul_overflow(count, element_bytes, &bytes);
  hsize_t file_bytes = 0;
  {
    Handle f(H5Iget_file_id(obj), H5Fclose);
    if (f) H5Fget_filesize(f.id(), &file_bytes);
  }
  bool filtered = false;
  if (H5Iget_type(obj) == H5I_DATASET) {
    Handle dcpl(H5Dget_create_plist(obj), H5Pclose);
    filtered = dcpl && H5Pget_nfilters(dcpl.id()) > 0;
  }
  const hsize_t limit = filtered ? 1024 * file_bytes + (hsize_t{1} << 20) : file_bytes;
  std::string file = "?";
  if (const ssize_t len = H5Fget_name(obj, nullptr, 0); len > 0) {
    file.assign(static_cast<std::size_t>(len) + 1, '\0');
    H5Fget_name(obj, file.data(), file.size());
    file.resize(static_cast<std::size_t>(len));
  }
  if (overflow || bytes > limit)
    throw InputError("'" + file + "': " + what + " would take " +
                     (overflow ? std::string("more than 2^64") : std::to_string(bytes)) +
                     " bytes, more than the file's " + std::to_string(file_bytes) +
                     " bytes can hold" + (filtered ? " compressed" : "") + " (damaged file)");
}

template <class T>
std::vector<T> read(hid_t parent, const std::string& name, std::vector<hsize_t>* dims_out,
                    int want_rank) {
  Handle d = open_dataset(parent, name);
  Handle ft(H5Dget_type(d.id()), H5Tclose);
  Handle s(H5Dget_space(d.id()), H5Sclose);
  const bool integral = std::is_integral_v<T>;
  const char* expected = integral ? "integers" : "numbers (floats or integers)";
  if (!ft || !s)
    throw InputError(where(parent, "dataset", name) +
                     " has no readable type or shape (damaged file); expected " + expected);
  const H5T_class_t c = H5Tget_class(ft.id());
  if (!(c == H5T_INTEGER || (!integral && c == H5T_FLOAT)))
    throw InputError(where(parent, "dataset", name) + " holds " + describe_type(ft.id()) +
                     "; expected " + expected);
  const H5S_class_t sc = H5Sget_simple_extent_type(s.id());
  const int rank = sc == H5S_SCALAR ? 0 : H5Sget_simple_extent_ndims(s.id());
  if ((sc != H5S_SIMPLE && sc != H5S_SCALAR) || rank < 0 || rank > H5S_MAX_RANK ||
      (want_rank >= 0 && rank != want_rank))
    throw InputError(where(parent, "dataset", name) + " is " + describe_space(s.id()) +
                     "; expected " +
                     (want_rank >= 0 ? "an array of rank " + std::to_string(want_rank)
                                     : std::string("an array")));
  std::vector<hsize_t> dims(static_cast<std::size_t>(rank));
  if (rank > 0) H5Sget_simple_extent_dims(s.id(), dims.data(), nullptr);
  // The element count, and a bound on it: uncompressed data cannot be larger than the file
  // (a damaged or crafted shape would otherwise ask for an allocation of any size).
  hsize_t n = 1;
  for (hsize_t k : dims)
    if (__builtin_mul_overflow(n, k, &n)) n = ~hsize_t{0};
  hsize_t bytes = 0;
  const bool overflow = __builtin_mul_overflow(n, H5Tget_size(ft.id()), &bytes);
  hsize_t file_bytes = 0;
  {
    Handle f(H5Iget_file_id(parent), H5Fclose);
    if (f) H5Fget_filesize(f.id(), &file_bytes);
  }
  Handle dcpl(H5Dget_create_plist(d.id()), H5Pclose);
  const bool filtered = dcpl && H5Pget_nfilters(dcpl.id()) > 0;
  const hsize_t limit = filtered ? 1024 * file_bytes + (hsize_t{1} << 20) : file_bytes;
  if (n > 0 && (overflow || bytes > limit || n > std::vector<T>().max_size()))
    throw InputError(where(parent, "dataset", name) + " is " + describe_space(s.id()) + " (" +
                     (overflow ? std::string("more than 2^64") : std::to_string(bytes)) +
                     " bytes), more than the file's " + std::to_string(file_bytes) +
                     " bytes can hold" + (filtered ? " compressed" : "") + " (damaged file)");
  std::vector<T> out(static_cast<std::size_t>(n));
  if (n > 0 && H5Dread(d.id(), native_type<T>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()) < 0)
    throw InputError(read_failed(parent, "dataset", name));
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
  template std::vector<T> read<T>(hid_t, const std::string&, std::vector<hsize_t>*, int);          \
  template void append<T>(hid_t, const std::string&, const T*, std::size_t,                        \
                          const std::vector<hsize_t>&);
CHUTE_H5_INSTANTIATE(double)
CHUTE_H5_INSTANTIATE(std::int64_t)
CHUTE_H5_INSTANTIATE(std::uint64_t)
CHUTE_H5_INSTANTIATE(std::int32_t)
CHUTE_H5_INSTANTIATE(std::uint32_t)
#undef CHUTE_H5_INSTANTIATE

} // namespace chute::dem::h5
