// The XDMF companion of a run file; why each snapshot is a virtual dataset in
// chute/dem/io/xdmf.hpp.
#include "chute/dem/io/xdmf.hpp"

#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>

#include "chute/common/error.hpp"
#include "chute/dem/io/h5.hpp"

namespace chute::dem::io {
namespace {

namespace fs = std::filesystem;

struct Field {
  const char* name;
  int rank; ///< of the (S, N[, 3]) source dataset
};
constexpr Field kFields[] = {{"position", 3}, {"velocity", 3}, {"omega", 3}, {"id", 2}};

std::string source_of(const Field& f) {
  return std::string("/particles/all/") + f.name + "/value";
}

std::string group_of(std::size_t k) {
  return "snapshot_" + std::to_string(k);
}

/// Row k of the source as an (N[, 3]) virtual dataset `name` in `group`.
void make_view(hid_t file, hid_t group, const Field& f, hsize_t k) {
  const std::string src = source_of(f);
  h5::Handle ds(H5Dopen2(file, src.c_str(), H5P_DEFAULT), H5Dclose);
  if (!ds) throw RunError("XDMF views: cannot open " + src);
  h5::Handle space(H5Dget_space(ds.id()), H5Sclose);
  h5::Handle type(H5Dget_type(ds.id()), H5Tclose);
  hsize_t dims[3] = {0, 0, 0};
  if (H5Sget_simple_extent_ndims(space.id()) != f.rank ||
      H5Sget_simple_extent_dims(space.id(), dims, nullptr) < 0 || k >= dims[0])
    throw RunError("XDMF views: " + src + " has an unexpected shape");
  const hsize_t start[3] = {k, 0, 0}, count[3] = {1, dims[1], dims[2]};
  if (H5Sselect_hyperslab(space.id(), H5S_SELECT_SET, start, nullptr, count, nullptr) < 0)
    throw RunError("XDMF views: cannot select row " + std::to_string(k) + " of " + src);
  h5::Handle view_space(H5Screate_simple(f.rank - 1, dims + 1, nullptr), H5Sclose);
  h5::Handle dcpl(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
  // "." : the source is in the view's own file, whatever that file is called later (the run
  // is written to RUN.h5.tmp and renamed).
  if (H5Pset_virtual(dcpl.id(), view_space.id(), ".", src.c_str(), space.id()) < 0)
    throw RunError("XDMF views: cannot map row " + std::to_string(k) + " of " + src);
  h5::Handle v(
      H5Dcreate2(group, f.name, type.id(), view_space.id(), H5P_DEFAULT, dcpl.id(), H5P_DEFAULT),
      H5Dclose);
  if (!v)
    throw RunError("XDMF views: cannot create the view of row " + std::to_string(k) + " of " + src);
}

} // namespace

void write_xdmf_views(hid_t file) {
  if (!h5::exists(file, "particles/all/position/value")) return;
  std::vector<hsize_t> dims;
  {
    h5::Handle ds(H5Dopen2(file, "/particles/all/position/value", H5P_DEFAULT), H5Dclose);
    h5::Handle space(H5Dget_space(ds.id()), H5Sclose);
    dims.resize(3);
    if (H5Sget_simple_extent_ndims(space.id()) != 3 ||
        H5Sget_simple_extent_dims(space.id(), dims.data(), nullptr) < 0)
      throw RunError("XDMF views: /particles/all/position/value is not (S, N, 3)");
  }
  h5::Handle top = h5::create_group(file, "xdmf");
  h5::attr(top.id(), "doc",
           "snapshot_<k>/<name>: row k of /particles/all/<name>/value as an HDF5 virtual dataset "
           "(no copy), for the XDMF readers of ParaView that cannot read hyperslabs (RUN.xmf); "
           "connectivity: 0..N-1, one vertex cell per grain");
  // 0..N-1: one vertex cell per grain (without cells, the Xdmf3 readers give points that
  // ParaView's representations draw nothing of).
  std::vector<std::int64_t> nodes(dims[1]);
  for (std::size_t i = 0; i < nodes.size(); ++i) nodes[i] = static_cast<std::int64_t>(i);
  h5::write(top.id(), "connectivity", nodes);
  for (hsize_t k = 0; k < dims[0]; ++k) {
    h5::Handle g = h5::create_group(top.id(), group_of(k));
    for (const Field& f : kFields) make_view(file, g.id(), f, k);
  }
}

void write_xdmf(const std::string& h5_path,
                const std::vector<std::pair<std::uint64_t, double>>& snapshots,
                std::size_t grains) {
  const fs::path h5 = fs::path(h5_path);
  const std::string xmf = (h5.parent_path() / h5.stem()).string() + ".xmf";
  const std::string file = h5.filename().string(); // relative: the pair can be moved together
  const std::string n = std::to_string(grains);
  std::ostringstream x;
  x << std::setprecision(17);
  x << "<?xml version=\"1.0\" ?>\n<!DOCTYPE Xdmf SYSTEM \"Xdmf.dtd\" []>\n<Xdmf Version=\"3.0\">\n"
    << " <Domain>\n  <Grid Name=\"particles\" GridType=\"Collection\" "
       "CollectionType=\"Temporal\">\n";
  // Every attribute spelled out: Xdmf3 takes no defaults for the number type.
  auto item = [&](std::size_t k, const char* name, bool vector, const char* type) {
    std::ostringstream d;
    d << "     <DataItem ItemType=\"Uniform\" Dimensions=\"" << n << (vector ? " 3" : "")
      << "\" NumberType=\"" << type << "\" Precision=\"8\" Format=\"HDF\">" << file << ":/xdmf/"
      << group_of(k) << "/" << name << "</DataItem>\n";
    return d.str();
  };
  for (std::size_t k = 0; k < snapshots.size(); ++k) {
    x << "   <Grid Name=\"step_" << snapshots[k].first << "\" GridType=\"Uniform\">\n"
      << "    <Time Value=\"" << snapshots[k].second << "\"/>\n"
      << "    <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" << n
      << "\" NodesPerElement=\"1\">\n     <DataItem Dimensions=\"" << n
      << "\" NumberType=\"Int\" Precision=\"8\" Format=\"HDF\">" << file
      << ":/xdmf/connectivity</DataItem>\n    </Topology>\n"
      << "    <Geometry GeometryType=\"XYZ\">\n"
      << item(k, "position", true, "Float") << "    </Geometry>\n";
    for (const char* a : {"velocity", "omega"})
      x << "    <Attribute Name=\"" << a << "\" AttributeType=\"Vector\" Center=\"Node\">\n"
        << item(k, a, true, "Float") << "    </Attribute>\n";
    x << "    <Attribute Name=\"id\" AttributeType=\"Scalar\" Center=\"Node\">\n"
      << item(k, "id", false, "Int") << "    </Attribute>\n   </Grid>\n";
  }
  x << "  </Grid>\n </Domain>\n</Xdmf>\n";
  const std::string tmp = xmf + ".tmp";
  {
    std::ofstream o(tmp, std::ios::binary | std::ios::trunc);
    o << x.str();
    o.flush();
    if (!o) throw RunError("cannot write '" + tmp + "'");
  }
  std::error_code ec;
  fs::rename(tmp, xmf, ec);
  if (ec) throw RunError("cannot rename '" + tmp + "' to '" + xmf + "': " + ec.message());
}

} // namespace chute::dem::io
