// Reader of the cross-section fields of a run file (chute/runfile/fields.hpp).
#include "chute/runfile/fields.hpp"

#include <hdf5.h>

#include <algorithm>
#include <cmath>
#include <sstream>

#include "chute/common/error.hpp"
#include "chute/dem/io/h5.hpp"

namespace chute::runfile {
namespace {

namespace h5 = chute::dem::h5;

std::string where(const std::string& path, const std::string& name) {
  return "'" + path + "': /fields/" + name;
}

std::string shape_text(const std::vector<hsize_t>& dims) {
  if (dims.empty()) return "a scalar";
  std::string s = "shape ";
  for (std::size_t k = 0; k < dims.size(); ++k) s += (k ? " x " : "") + std::to_string(dims[k]);
  return s;
}

/// The shape of dataset `name` of /fields, read from its header only (no data): a damaged
/// header must not decide an allocation before it is checked.
std::vector<hsize_t> dataset_shape(hid_t g, const std::string& path, const std::string& name) {
  if (!h5::exists(g, name)) throw InputError(where(path, name) + " is absent");
  {
    h5::Handle o(H5Oopen(g, name.c_str(), H5P_DEFAULT), H5Oclose);
    if (!o || H5Iget_type(o.id()) != H5I_DATASET)
      throw InputError(where(path, name) + " is not a dataset (damaged or foreign file)");
  }
  h5::Handle d(H5Dopen2(g, name.c_str(), H5P_DEFAULT), H5Dclose);
  h5::Handle s(d ? H5Dget_space(d.id()) : H5I_INVALID_HID, H5Sclose);
  if (!d || !s) throw InputError(where(path, name) + " cannot be opened (damaged file)");
  const H5S_class_t c = H5Sget_simple_extent_type(s.id());
  if (c == H5S_SCALAR) return {};
  const int rank = H5Sget_simple_extent_ndims(s.id());
  if (c != H5S_SIMPLE || rank < 0 || rank > H5S_MAX_RANK)
    throw InputError(where(path, name) + " has no readable shape (damaged file)");
  std::vector<hsize_t> dims(static_cast<std::size_t>(rank));
  if (rank > 0) H5Sget_simple_extent_dims(s.id(), dims.data(), nullptr);
  return dims;
}

double positive_attr(hid_t g, const std::string& path, const char* name) {
  double v = 0.0;
  if (!h5::read_attr(g, name, v))
    throw InputError("'" + path + "': /fields has no attribute '" + name +
                     "' (required: the grid spacing and the channel width)");
  if (!(std::isfinite(v) && v > 0.0)) {
    std::ostringstream os;
    os << v;
    throw InputError(
        out_of_range_message("'" + path + "': /fields@" + name, os.str(), "finite and > 0"));
  }
  return v;
}

/// Cell centres of one axis: 1-D, 1 to kMaxFieldGridCells long, at (i + 1/2) h as the engine
/// writes them (a tolerance for float32 copies).
std::vector<double> axis(hid_t g, const std::string& path, const char* name, double h) {
  const std::vector<hsize_t> dims = dataset_shape(g, path, name);
  if (dims.size() != 1 || dims[0] < 1 || dims[0] > kMaxFieldGridCells)
    throw InputError(where(path, name) + " is " + shape_text(dims) + "; expected 1-D with 1 to " +
                     std::to_string(kMaxFieldGridCells) + " cell centres");
  std::vector<double> c = h5::read<double>(g, name, nullptr, 1);
  for (std::size_t i = 0; i < c.size(); ++i) {
    const double want = (static_cast<double>(i) + 0.5) * h;
    if (!(std::abs(c[i] - want) <= 1e-4 * h + 1e-7 * std::abs(want))) {
      std::ostringstream os;
      os << where(path, name) << "[" << i << "] = " << c[i] << " is not the centre " << want
         << " of cell " << i << " of spacing " << h << " (the grid attribute and the centres "
         << "disagree: damaged file)";
      throw InputError(os.str());
    }
  }
  return c;
}

std::vector<std::string> links(hid_t g) {
  std::vector<std::string> out;
  H5G_info_t info{};
  if (H5Gget_info(g, &info) < 0) return out;
  for (hsize_t i = 0; i < info.nlinks && i < 100000; ++i) {
    const ssize_t len =
        H5Lget_name_by_idx(g, ".", H5_INDEX_NAME, H5_ITER_INC, i, nullptr, 0, H5P_DEFAULT);
    if (len <= 0 || len > 4096) continue;
    std::string s(static_cast<std::size_t>(len), '\0');
    H5Lget_name_by_idx(g, ".", H5_INDEX_NAME, H5_ITER_INC, i, s.data(),
                       static_cast<std::size_t>(len) + 1, H5P_DEFAULT);
    out.push_back(s);
  }
  return out;
}

} // namespace

bool FieldsInventory::has(const std::string& name) const {
  return std::find(maps.begin(), maps.end(), name) != maps.end();
}

const std::vector<double>& CrossSectionFields::map(const std::string& name) const {
  auto it = maps.find(name);
  if (it == maps.end())
    throw InputError("'" + path + "': /fields/" + name + " was not read (absent from the file)");
  return it->second;
}

FieldsInventory inspect_fields(const std::string& path) {
  h5::Quiet quiet;
  const h5::Handle f = h5::open_file(path, false);
  FieldsInventory inv;
  if (!h5::exists(f.id(), "fields")) return inv;
  const h5::Handle g = h5::open_group(f.id(), "fields");
  inv.present = true;
  h5::read_attr(g.id(), "dropped_fields", inv.dropped);
  for (const auto& name : links(g.id())) {
    h5::Handle o(H5Oopen(g.id(), name.c_str(), H5P_DEFAULT), H5Oclose);
    if (!o || H5Iget_type(o.id()) != H5I_DATASET) continue;
    h5::Handle s(H5Dget_space(o.id()), H5Sclose);
    if (s && H5Sget_simple_extent_ndims(s.id()) == 2) inv.maps.push_back(name);
  }
  return inv;
}

CrossSectionFields read_fields(const std::string& path, const std::vector<std::string>& required,
                               const std::vector<std::string>& optional) {
  h5::Quiet quiet;
  const h5::Handle f = h5::open_file(path, false);
  if (!h5::exists(f.id(), "fields"))
    throw InputError("'" + path + "' has no /fields (its run had no fields, profiles or order " +
                     "diagnostics)");
  const h5::Handle g = h5::open_group(f.id(), "fields");
  CrossSectionFields out;
  out.path = path;
  out.dy = positive_attr(g.id(), path, "dy");
  out.dz = positive_attr(g.id(), path, "dz");
  out.width = positive_attr(g.id(), path, "width");
  long long periodic = 0;
  h5::read_attr(g.id(), "periodic_y", periodic);
  out.periodic_y = periodic != 0;
  h5::read_attr(g.id(), "kernel", out.kernel);
  h5::read_attr(g.id(), "cg_width", out.cg_width);
  out.y = axis(g.id(), path, "y", out.dy);
  out.z = axis(g.id(), path, "z", out.dz);
  out.n_y = out.y.size();
  out.n_z = out.z.size();
  if (out.n_y * out.n_z > kMaxFieldGridCells) // each <= 5e7: the product cannot overflow
    throw InputError("'" + path + "': /fields is " + std::to_string(out.n_z) + " x " +
                     std::to_string(out.n_y) + " cells; at most " +
                     std::to_string(kMaxFieldGridCells) + " (damaged file)");
  const double span = static_cast<double>(out.n_y) * out.dy;
  if (!(std::abs(span - out.width) <= 1e-6 * out.width + 1e-4 * out.dy)) {
    std::ostringstream os;
    os << "'" << path << "': /fields has " << out.n_y << " y cells of dy = " << out.dy
       << " spanning " << span << ", not the width " << out.width << " (damaged file)";
    throw InputError(os.str());
  }
  auto take = [&](const std::string& name) {
    const std::vector<hsize_t> dims = dataset_shape(g.id(), path, name);
    if (dims.size() != 2 || dims[0] != out.n_z || dims[1] != out.n_y)
      throw InputError(where(path, name) + " is " + shape_text(dims) + "; expected shape " +
                       std::to_string(out.n_z) + " x " + std::to_string(out.n_y) +
                       " ([n_z][n_y], the lengths of /fields/z and /fields/y)");
    out.maps[name] = h5::read<double>(g.id(), name, nullptr, 2); // numbers, any float width
  };
  for (const auto& name : required) take(name);
  for (const auto& name : optional)
    if (h5::exists(g.id(), name)) take(name);
  return out;
}

} // namespace chute::runfile
