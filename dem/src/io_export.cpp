// The summary copy of a run file (chute/dem/io/export.hpp). Groups and attributes are recreated
// one by one so that large datasets can be re-chunked and compressed on the way: a run's fields
// are mostly zeros above the flow and shrink ~10x, which is what makes committing them sensible.
#include "chute/dem/io/export.hpp"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "chute/common/error.hpp"
#include "chute/common/provenance.hpp"
#include "chute/dem/io/h5.hpp"
#include "chute/runfile/summary.hpp"

namespace chute::dem::io {
namespace {

namespace fs = std::filesystem;

void copy_attributes(hid_t from, hid_t to) {
  H5O_info_t info;
  if (H5Oget_info(from, &info) < 0) throw InputError("cannot read attributes while exporting");
  for (hsize_t i = 0; i < info.num_attrs; ++i) {
    h5::Handle a(H5Aopen_by_idx(from, ".", H5_INDEX_NAME, H5_ITER_INC, i, H5P_DEFAULT, H5P_DEFAULT),
                 H5Aclose);
    if (!a) throw InputError("cannot read an attribute while exporting");
    char name[512];
    H5Aget_name(a.id(), sizeof name, name);
    h5::Handle type(H5Aget_type(a.id()), H5Tclose), space(H5Aget_space(a.id()), H5Sclose);
    std::vector<unsigned char> buf(H5Aget_storage_size(a.id()) + H5Tget_size(type.id()));
    const bool vlen = H5Tis_variable_str(type.id()) > 0;
    if (vlen) {
      const auto count = static_cast<std::size_t>(H5Sget_simple_extent_npoints(space.id()));
      buf.assign(std::max<std::size_t>(count, 1) * sizeof(char*), 0);
    }
    if (H5Aread(a.id(), type.id(), buf.data()) < 0)
      throw InputError(std::string("cannot read attribute '") + name + "' while exporting");
    h5::Handle b(H5Acreate2(to, name, type.id(), space.id(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
    if (!b || H5Awrite(b.id(), type.id(), buf.data()) < 0)
      throw RunError(std::string("cannot write attribute '") + name + "' while exporting");
    if (vlen) H5Dvlen_reclaim(type.id(), space.id(), H5P_DEFAULT, buf.data());
  }
}

/// Whole, contiguous numeric datasets above this size are compressed; chunked (appendable)
/// series and strings are copied as they are by H5Ocopy.
constexpr hsize_t kCompressAbove = 4096;

void copy_dataset(hid_t from_parent, hid_t to_parent, const std::string& name, int level) {
  h5::Handle d(H5Dopen2(from_parent, name.c_str(), H5P_DEFAULT), H5Dclose);
  h5::Handle type(H5Dget_type(d.id()), H5Tclose), space(H5Dget_space(d.id()), H5Sclose);
  h5::Handle dcpl(H5Dget_create_plist(d.id()), H5Pclose);
  const H5T_class_t cls = H5Tget_class(type.id());
  const bool numeric = cls == H5T_FLOAT || cls == H5T_INTEGER;
  const int rank = H5Sget_simple_extent_ndims(space.id());
  const hsize_t bytes = H5Dget_storage_size(d.id());
  if (level <= 0 || !numeric || H5Pget_layout(dcpl.id()) != H5D_CONTIGUOUS || rank < 1 ||
      bytes <= kCompressAbove) {
    if (H5Ocopy(from_parent, name.c_str(), to_parent, name.c_str(), H5P_DEFAULT, H5P_DEFAULT) < 0)
      throw RunError("cannot copy dataset '" + name + "' while exporting");
    return;
  }
  std::vector<hsize_t> dims(static_cast<std::size_t>(rank));
  H5Sget_simple_extent_dims(space.id(), dims.data(), nullptr);
  // Chunks of whole rows up to ~256 kB keep random access cheap for h5py and ParaView.
  std::vector<hsize_t> chunk = dims;
  const hsize_t elem = H5Tget_size(type.id());
  hsize_t row = elem;
  for (int i = 1; i < rank; ++i) row *= dims[static_cast<std::size_t>(i)];
  chunk[0] = std::clamp<hsize_t>((256 * 1024) / std::max<hsize_t>(row, 1), 1, dims[0]);
  h5::Handle out_dcpl(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
  H5Pset_chunk(out_dcpl.id(), rank, chunk.data());
  H5Pset_shuffle(out_dcpl.id());
  H5Pset_deflate(out_dcpl.id(), static_cast<unsigned>(level));
  std::vector<unsigned char> buf(static_cast<std::size_t>(H5Sget_simple_extent_npoints(space.id()) *
                                                          static_cast<hssize_t>(elem)));
  if (H5Dread(d.id(), type.id(), H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data()) < 0)
    throw InputError("cannot read dataset '" + name + "' while exporting (damaged file?)");
  h5::Handle o(H5Dcreate2(to_parent, name.c_str(), type.id(), space.id(), H5P_DEFAULT,
                          out_dcpl.id(), H5P_DEFAULT),
               H5Dclose);
  if (!o || H5Dwrite(o.id(), type.id(), H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data()) < 0)
    throw RunError("cannot write dataset '" + name + "' while exporting");
  copy_attributes(d.id(), o.id());
}

struct Walk {
  hid_t to;
  int level;
  bool keep_particles;
  bool top;
};

void copy_group(hid_t from, hid_t to, int level, bool keep_particles, bool top);

herr_t visit(hid_t from, const char* name, const H5L_info_t*, void* op) {
  const auto* w = static_cast<const Walk*>(op);
  const std::string n = name;
  if (w->top && (n == "checkpoint" || (n == "particles" && !w->keep_particles))) return 0;
  H5O_info_t info;
  if (H5Oget_info_by_name(from, name, &info, H5P_DEFAULT) < 0) return -1;
  try {
    if (info.type == H5O_TYPE_GROUP) {
      h5::Handle g(H5Gopen2(from, name, H5P_DEFAULT), H5Gclose);
      h5::Handle h(H5Gcreate2(w->to, name, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
      if (!g || !h) return -1;
      copy_attributes(g.id(), h.id());
      copy_group(g.id(), h.id(), w->level, w->keep_particles, false);
    } else if (info.type == H5O_TYPE_DATASET) {
      copy_dataset(from, w->to, n, w->level);
    } else if (H5Ocopy(from, name, w->to, name, H5P_DEFAULT, H5P_DEFAULT) < 0) {
      return -1;
    }
  } catch (...) {
    return -1;
  }
  return 0;
}

void copy_group(hid_t from, hid_t to, int level, bool keep_particles, bool top) {
  Walk w{to, level, keep_particles, top};
  hsize_t idx = 0;
  if (H5Literate(from, H5_INDEX_NAME, H5_ITER_INC, &idx, visit, &w) < 0)
    throw RunError("export failed while copying the run file's objects");
}

} // namespace

void export_run(const std::string& in, const std::string& out, const ExportOptions& options) {
  if (options.deflate_level < 0 || options.deflate_level > 9)
    throw InputError("--deflate " + std::to_string(options.deflate_level) +
                     ": gzip level must be in [0, 9]");
  const runfile::RunSummary s = runfile::read_run_summary(in); // clear error if not a run file
  if (s.state == "running")
    throw InputError("'" + in +
                     "' is still running (or was interrupted): finish or resume it "
                     "first; an export drops the checkpoint a resume needs");
  if (fs::exists(out) && !options.overwrite)
    throw InputError("output file '" + out + "' exists; replace it with --overwrite");
  if (fs::exists(out) && fs::equivalent(in, out))
    throw InputError("export to '" + out + "' would replace its own input");
  const std::string tmp = out + ".tmp";
  {
    h5::Quiet quiet;
    h5::Handle src = h5::open_file(in, false);
    h5::Handle dst = h5::create_file(tmp);
    { // attributes live on the root group, not on the file handle
      h5::Handle a = h5::open_group(src.id(), "/"), b = h5::open_group(dst.id(), "/");
      copy_attributes(a.id(), b.id());
    }
    copy_group(src.id(), dst.id(), options.deflate_level, options.keep_particles, true);
    h5::Handle pv = h5::exists(dst.id(), "provenance") ? h5::open_group(dst.id(), "provenance")
                                                       : h5::create_group(dst.id(), "provenance");
    H5Adelete(pv.id(), "exported_from");
    H5Adelete(pv.id(), "export_command");
    h5::attr(pv.id(), "exported_from", fs::absolute(in).string());
    h5::attr(pv.id(), "export_command", command_line());
    H5Adelete(dst.id(), "chute_content");
    h5::attr(dst.id(), "chute_content",
             options.keep_particles ? "export without checkpoint" : "summary export");
  }
  std::error_code ec;
  fs::rename(tmp, out, ec);
  if (ec) throw RunError("cannot rename '" + tmp + "' to '" + out + "': " + ec.message());
  runfile::read_run_summary(out); // the copy must read back like the original
}

} // namespace chute::dem::io
