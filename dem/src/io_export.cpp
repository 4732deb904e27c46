// The summary copy of a run file (chute/dem/io/export.hpp). Groups and attributes are recreated
// one by one so that large datasets can be re-chunked and compressed on the way. The
// cross-section fields are most of a run's measurements by size (33 maps of n_z x n_y doubles):
// the export keeps the ones the project reads, crops the empty rows above the flow, and writes
// them shuffled + gzip'd, which is what makes committing them sensible.
#include "chute/dem/io/export.hpp"
#include "chute/dem/run_continuation.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <exception>
#include <filesystem>
#include <limits>
#include <set>
#include <string>
#include <vector>

#include "chute/common/error.hpp"
#include "chute/common/provenance.hpp"
#include "chute/common/version.hpp"
#include "chute/dem/diagnostics/regime.hpp"
#include "chute/dem/diagnostics/vorticity.hpp"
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
    const bool vlen = H5Tis_variable_str(type.id()) > 0;
    const hssize_t points = H5Sget_simple_extent_npoints(space.id());
    if (points < 0) throw InputError(std::string("attribute '") + name + "' has no shape");
    h5::check_fits_in_file(a.id(), static_cast<hsize_t>(points),
                           vlen ? 1 : H5Tget_size(type.id()),
                           std::string("attribute '") + name + "'");
    std::vector<unsigned char> buf(H5Aget_storage_size(a.id()) + H5Tget_size(type.id()));
    if (vlen) buf.assign(std::max<std::size_t>(static_cast<std::size_t>(points), 1) * sizeof(char*), 0);
    if (H5Aread(a.id(), type.id(), buf.data()) < 0)
      throw InputError(std::string("cannot read attribute '") + name + "' while exporting");
    h5::Handle b(H5Acreate2(to, name, type.id(), space.id(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
    if (!b || H5Awrite(b.id(), type.id(), buf.data()) < 0)
      throw RunError(std::string("cannot write attribute '") + name + "' while exporting");
    if (vlen) H5Dvlen_reclaim(type.id(), space.id(), H5P_DEFAULT, buf.data());
  }
}

/// Whole, contiguous numeric datasets above this size are compressed; chunked (appendable)
/// series and strings are copied as they are by H5Ocopy. The cross-section fields are always
/// re-written (the run writes them chunked without shuffle; an export may crop them).
constexpr hsize_t kCompressAbove = 4096;

/// Re-writes dataset `name` with only its first `rows` rows (all of them when `rows` is larger),
/// shuffled + gzip-compressed when numeric, larger than kCompressAbove and `level` > 0, with its
/// attributes. The values are the bytes of the source, in the file's own type. Returns whether
/// every dropped row is a byte copy of the last kept one (true when none is dropped).
bool write_rows(hid_t from_parent, hid_t to_parent, const std::string& name, hsize_t rows,
                int level, bool float32 = false) {
  h5::Handle d(H5Dopen2(from_parent, name.c_str(), H5P_DEFAULT), H5Dclose);
  if (!d) throw InputError("cannot open dataset '" + name + "' while exporting");
  h5::Handle type(H5Dget_type(d.id()), H5Tclose), space(H5Dget_space(d.id()), H5Sclose);
  const H5T_class_t cls = H5Tget_class(type.id());
  const bool numeric = cls == H5T_FLOAT || cls == H5T_INTEGER;
  const int rank = H5Sget_simple_extent_ndims(space.id());
  if (rank < 1) throw InputError("dataset '" + name + "' is not an array (damaged file?)");
  std::vector<hsize_t> dims(static_cast<std::size_t>(rank));
  H5Sget_simple_extent_dims(space.id(), dims.data(), nullptr);
  const hsize_t elem = H5Tget_size(type.id());
  hsize_t count = 1;
  for (hsize_t k : dims)
    if (__builtin_mul_overflow(count, k, &count)) count = ~hsize_t{0};
  h5::check_fits_in_file(d.id(), count, elem, "dataset '" + name + "'");
  hsize_t row = elem; // bytes of one row (one index of the first dimension)
  for (int i = 1; i < rank; ++i) row *= dims[static_cast<std::size_t>(i)];
  std::vector<unsigned char> buf(static_cast<std::size_t>(dims[0] * row));
  if (!buf.empty() && H5Dread(d.id(), type.id(), H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data()) < 0)
    throw InputError("cannot read dataset '" + name + "' while exporting (damaged file?)");
  std::vector<hsize_t> out_dims = dims;
  out_dims[0] = std::min(rows, dims[0]);
  const hsize_t bytes = out_dims[0] * row;
  h5::Handle out_space(H5Screate_simple(rank, out_dims.data(), nullptr), H5Sclose);
  h5::Handle out_dcpl(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
  if (level > 0 && numeric && bytes > kCompressAbove) {
    // Chunks of whole rows up to ~256 kB keep random access cheap for h5py and ParaView.
    std::vector<hsize_t> chunk = out_dims;
    chunk[0] = std::clamp<hsize_t>((256 * 1024) / std::max<hsize_t>(row, 1), 1, out_dims[0]);
    if (H5Pset_chunk(out_dcpl.id(), rank, chunk.data()) < 0 || H5Pset_shuffle(out_dcpl.id()) < 0 ||
        H5Pset_deflate(out_dcpl.id(), static_cast<unsigned>(level)) < 0)
      throw RunError("cannot set up the compression of dataset '" + name + "'");
  }
  // 64-bit floats stored as 32-bit ones when asked: HDF5 converts on the write.
  const bool narrow = float32 && cls == H5T_FLOAT && elem == 8;
  h5::Handle o(H5Dcreate2(to_parent, name.c_str(), narrow ? H5T_IEEE_F32LE : type.id(),
                          out_space.id(), H5P_DEFAULT, out_dcpl.id(), H5P_DEFAULT),
               H5Dclose);
  // Rows are the leading index of a row-major array: the kept rows are a prefix of the buffer.
  if (!o ||
      (bytes > 0 && H5Dwrite(o.id(), type.id(), H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data()) < 0))
    throw RunError("cannot write dataset '" + name + "' while exporting");
  copy_attributes(d.id(), o.id());
  bool repeats = out_dims[0] > 0 || dims[0] == 0;
  for (hsize_t k = out_dims[0]; repeats && k < dims[0]; ++k)
    repeats = std::memcmp(buf.data() + k * row, buf.data() + (out_dims[0] - 1) * row,
                          static_cast<std::size_t>(row)) == 0;
  return repeats;
}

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
  write_rows(from_parent, to_parent, name, std::numeric_limits<hsize_t>::max(), level);
}

// ---- /fields: which fields, how many rows --------------------------------------------------

constexpr const char* kFieldsAttrDropped = "dropped_fields";

std::vector<std::string> split_list(const std::string& s) {
  std::vector<std::string> out;
  std::size_t pos = 0;
  while (pos < s.size()) {
    const std::size_t next = std::min(s.find(',', pos), s.size());
    if (next > pos) out.push_back(s.substr(pos, next - pos));
    pos = next + 1;
  }
  return out;
}

std::string join(const std::vector<std::string>& v, const char* sep = ", ") {
  std::string out;
  for (const auto& s : v) out += (out.empty() ? "" : sep) + s;
  return out;
}

std::string fmt(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

/// The shape of a dataset of a group (empty when it is no dataset).
std::vector<hsize_t> shape_of(hid_t group, const std::string& name) {
  H5O_info_t info;
  if (H5Oget_info_by_name(group, name.c_str(), &info, H5P_DEFAULT) < 0 ||
      info.type != H5O_TYPE_DATASET)
    return {};
  h5::Handle d(H5Dopen2(group, name.c_str(), H5P_DEFAULT), H5Dclose);
  h5::Handle space(H5Dget_space(d.id()), H5Sclose);
  const int rank = H5Sget_simple_extent_ndims(space.id());
  std::vector<hsize_t> dims(static_cast<std::size_t>(std::max(rank, 0)));
  if (rank > 0) H5Sget_simple_extent_dims(space.id(), dims.data(), nullptr);
  return dims;
}

/// The plan for /fields, worked out from the input before anything is written.
struct FieldPlan {
  bool present = false;
  std::set<std::string> fields;  ///< the input's 2-D datasets (the cross-section fields)
  std::set<std::string> keep;    ///< of those, the ones written
  std::set<std::string> dropped; ///< by this export and, as recorded, by earlier ones
  hsize_t n_z = 0;               ///< rows of the input's grid (length of /fields/z)
  hsize_t n_z_keep = 0;          ///< rows written
  hsize_t n_y = 0;
  double dz = 0, z_min = 0, z_max = 0, z_max_keep = 0;
  hsize_t n_z_original = 0; ///< the run's grid (an earlier export's record, or n_z)
  double z_max_original = 0;
  std::string crop;             ///< what was done, in words
  bool earlier_lossless = true; ///< an earlier export's crop lost nothing
  bool float32 = false;         ///< store the kept fields as 32-bit floats
};

FieldPlan plan_fields(hid_t src, const std::string& in, const ExportOptions& o) {
  FieldPlan p;
  if (!o.fields.empty() && o.all_fields)
    throw InputError("--fields and --all-fields exclude each other");
  if (!(o.crop_margin >= 0) || !std::isfinite(o.crop_margin))
    throw InputError("--crop-margin " + fmt(o.crop_margin) + ": must be in [0, inf) D");
  if (!h5::exists(src, "fields")) {
    if (!o.fields.empty())
      throw InputError("--fields: '" + in + "' has no /fields (its run did not compute them)");
    return p;
  }
  p.present = true;
  h5::Handle g = h5::open_group(src, "fields");
  H5G_info_t info;
  if (H5Gget_info(g.id(), &info) < 0) throw InputError("cannot list /fields of '" + in + "'");
  for (hsize_t i = 0; i < info.nlinks; ++i) {
    const ssize_t len =
        H5Lget_name_by_idx(g.id(), ".", H5_INDEX_NAME, H5_ITER_INC, i, nullptr, 0, H5P_DEFAULT);
    if (len < 0) throw InputError("cannot list /fields of '" + in + "'");
    std::string name(static_cast<std::size_t>(len), '\0');
    H5Lget_name_by_idx(g.id(), ".", H5_INDEX_NAME, H5_ITER_INC, i, name.data(),
                       static_cast<std::size_t>(len) + 1, H5P_DEFAULT);
    if (shape_of(g.id(), name).size() == 2) p.fields.insert(name);
  }
  std::string earlier;
  if (h5::read_attr(g.id(), kFieldsAttrDropped, earlier))
    for (const auto& n : split_list(earlier)) p.dropped.insert(n);

  // Which fields.
  if (o.all_fields) {
    p.keep = p.fields;
  } else if (!o.fields.empty()) {
    for (const auto& n : o.fields) {
      if (n == "y" || n == "z") continue; // the grid: always kept
      if (p.fields.count(n)) {
        p.keep.insert(n);
        continue;
      }
      std::string why = "--fields: no field '" + n + "' in /fields of '" + in + "'";
      if (p.dropped.count(n)) why += " (an earlier export dropped it)";
      throw InputError(why + "; its fields are: " +
                       join(std::vector<std::string>(p.fields.begin(), p.fields.end())));
    }
  } else {
    for (const auto& n : default_export_fields())
      if (p.fields.count(n)) p.keep.insert(n);
  }
  for (const auto& n : p.fields)
    if (!p.keep.count(n)) p.dropped.insert(n);

  // The grid: /fields/z (cell centres) and dz.
  std::vector<double> z;
  if (h5::exists(g.id(), "z") && shape_of(g.id(), "z").size() == 1)
    z = h5::read<double>(g.id(), "z");
  if (h5::exists(g.id(), "y") && shape_of(g.id(), "y").size() == 1)
    p.n_y = shape_of(g.id(), "y")[0];
  p.n_z = z.size();
  if (!h5::read_attr(g.id(), "dz", p.dz) && z.size() > 1) p.dz = z[1] - z[0];
  if (!z.empty()) {
    p.z_min = z.front() - 0.5 * p.dz;
    p.z_max = z.back() + 0.5 * p.dz;
  }
  long long n0 = -1;
  p.n_z_original =
      h5::read_attr(g.id(), "n_z_original", n0) && n0 >= 0 ? static_cast<hsize_t>(n0) : p.n_z;
  if (!h5::read_attr(g.id(), "z_max_original", p.z_max_original)) p.z_max_original = p.z_max;

  // How many rows: up to the last one where phi is non-zero (NaN counts as non-zero), + margin.
  p.n_z_keep = p.n_z;
  const std::vector<hsize_t> phi_shape = shape_of(g.id(), "phi");
  if (!o.crop) {
    p.crop = "not cropped (--no-crop)";
  } else if (p.n_z == 0 || phi_shape.size() != 2 || phi_shape[0] != p.n_z || !(p.dz > 0)) {
    p.crop = "not cropped (no /fields/phi on the /fields/z grid)";
  } else {
    const std::vector<double> phi = h5::read<double>(g.id(), "phi");
    const std::size_t cols = static_cast<std::size_t>(phi_shape[1]);
    std::size_t last = 0;
    bool any = false;
    for (std::size_t k = 0; k < p.n_z; ++k)
      for (std::size_t j = 0; j < cols; ++j)
        if (!(phi[k * cols + j] == 0.0)) {
          last = k;
          any = true;
          break;
        }
    const auto margin = static_cast<hsize_t>(std::ceil(o.crop_margin / p.dz - 1e-9));
    if (!any) {
      p.crop = "not cropped (phi is zero everywhere)";
    } else if (last + 1 + margin >= p.n_z) {
      p.n_z_keep = p.n_z;
      p.crop = last + 1 == p.n_z ? "not cropped (phi is non-zero up to the top row of the grid)"
                                 : "not cropped (phi is non-zero within the margin of the top)";
    } else {
      p.n_z_keep = last + 1 + margin;
      p.crop = "rows above the last with phi != 0 (row " + std::to_string(last) +
               ", z = " + fmt(z[last]) + ") + " + std::to_string(margin) + " rows (" +
               fmt(o.crop_margin) + " D) dropped: z in [" + fmt(p.z_min) + ", " +
               fmt(z[p.n_z_keep - 1] + 0.5 * p.dz) + "] kept of [" + fmt(p.z_min) + ", " +
               fmt(p.z_max) + "]";
    }
  }
  p.z_max_keep = p.n_z_keep ? z[p.n_z_keep - 1] + 0.5 * p.dz : p.z_max;
  // A re-export: what the earlier export cropped stays on record.
  std::string earlier_crop;
  if (h5::read_attr(g.id(), "crop", earlier_crop) && !earlier_crop.empty())
    p.crop += "; earlier export: " + earlier_crop;
  long long earlier_lossless = 1;
  if (h5::read_attr(g.id(), "crop_lossless", earlier_lossless))
    p.earlier_lossless = earlier_lossless != 0;
  return p;
}

/// /fields of the output: the kept fields and the grid, cropped alike, and the record. Returns
/// whether the crop lost nothing: every dropped row of every kept field repeats its top kept row.
bool copy_fields(hid_t from, hid_t to, const FieldPlan& p, int level) {
  std::vector<std::string> differ; // kept fields whose dropped rows are not the top row again
  H5G_info_t info;
  if (H5Gget_info(from, &info) < 0) throw InputError("cannot list /fields while exporting");
  for (hsize_t i = 0; i < info.nlinks; ++i) {
    const ssize_t len =
        H5Lget_name_by_idx(from, ".", H5_INDEX_NAME, H5_ITER_INC, i, nullptr, 0, H5P_DEFAULT);
    std::string name(static_cast<std::size_t>(std::max<ssize_t>(len, 0)), '\0');
    H5Lget_name_by_idx(from, ".", H5_INDEX_NAME, H5_ITER_INC, i, name.data(), name.size() + 1,
                       H5P_DEFAULT);
    const std::vector<hsize_t> shape = shape_of(from, name);
    if (p.fields.count(name)) {
      if (!p.keep.count(name)) continue;
      // Fields on the grid lose the cropped rows; any other 2-D dataset is written whole.
      if (!write_rows(from, to, name, shape[0] == p.n_z ? p.n_z_keep : shape[0], level, p.float32))
        differ.push_back(name);
    } else if (name == "z" && shape.size() == 1) {
      write_rows(from, to, name, p.n_z_keep, level);
    } else if (!shape.empty()) {
      copy_dataset(from, to, name, level);
    } else if (H5Ocopy(from, name.c_str(), to, name.c_str(), H5P_DEFAULT, H5P_DEFAULT) < 0) {
      throw RunError("cannot copy /fields/" + name + " while exporting");
    }
  }
  {
    std::string earlier;
    h5::read_attr(from, "precision", earlier);
    H5Adelete(to, "precision"); // copied with the group's attributes
    h5::attr(to, "precision", p.float32 || earlier == "float32" ? "float32" : "float64");
  }
  // The record: the grid of this file and of the run, what is missing and why.
  h5::attr(to, "n_y", static_cast<long long>(p.n_y));
  h5::attr(to, "n_z", static_cast<long long>(p.n_z_keep));
  h5::attr(to, "z_min", p.z_min);
  h5::attr(to, "z_max", p.z_max_keep);
  h5::attr(to, "n_z_original", static_cast<long long>(p.n_z_original));
  h5::attr(to, "z_max_original", p.z_max_original);
  h5::attr(to, kFieldsAttrDropped,
           join(std::vector<std::string>(p.dropped.begin(), p.dropped.end()), ","));
  // Above the flow every map is constant in z (phi, rho and stresses 0, velocities and T NaN,
  // the stream function its column total): the dropped rows are the top row repeated, and a
  // reader may restore the run's grid exactly. Recorded, not assumed.
  h5::attr(to, "crop_lossless", static_cast<long long>(differ.empty() && p.earlier_lossless));
  h5::attr(to, "crop",
           differ.empty()
               ? p.crop
               : p.crop + "; the dropped rows differ from the top kept row in: " + join(differ));
  return differ.empty() && p.earlier_lossless;
}

struct Walk {
  hid_t to;
  int level;
  bool keep_particles;
  bool top;
  const FieldPlan* fields;
  std::exception_ptr* error; ///< the first failure, rethrown by copy_group
  bool* crop_lossless;       ///< set by copy_fields
};

void copy_group(hid_t from, const Walk& w);

herr_t visit(hid_t from, const char* name, const H5L_info_t*, void* op) {
  const auto* w = static_cast<const Walk*>(op);
  const std::string n = name;
  // /xdmf holds views of /particles for RUN.xmf (io/xdmf.hpp): a copy would turn them into
  // real data, and an export has no .xmf.
  if (w->top && (n == "checkpoint" || n == "xdmf" || (n == "particles" && !w->keep_particles)))
    return 0;
  H5O_info_t info;
  if (H5Oget_info_by_name(from, name, &info, H5P_DEFAULT) < 0) return -1;
  try {
    if (info.type == H5O_TYPE_GROUP) {
      h5::Handle g(H5Gopen2(from, name, H5P_DEFAULT), H5Gclose);
      h5::Handle h(H5Gcreate2(w->to, name, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
      if (!g || !h) return -1;
      copy_attributes(g.id(), h.id());
      if (w->top && n == "fields" && w->fields->present)
        *w->crop_lossless = copy_fields(g.id(), h.id(), *w->fields, w->level);
      else
        copy_group(g.id(), Walk{h.id(), w->level, w->keep_particles, false, w->fields, w->error,
                                w->crop_lossless});
    } else if (info.type == H5O_TYPE_DATASET) {
      copy_dataset(from, w->to, n, w->level);
    } else if (H5Ocopy(from, name, w->to, name, H5P_DEFAULT, H5P_DEFAULT) < 0) {
      return -1;
    }
  } catch (...) {
    if (!*w->error) *w->error = std::current_exception();
    return -1;
  }
  return 0;
}

void copy_group(hid_t from, const Walk& w) {
  hsize_t idx = 0;
  if (H5Literate(from, H5_INDEX_NAME, H5_ITER_INC, &idx, visit, const_cast<Walk*>(&w)) < 0) {
    if (*w.error) std::rethrow_exception(*w.error);
    throw RunError("export failed while copying the run file's objects");
  }
}

/// /history of a continuation: the V_L series of every earlier file of its chain of sources
/// (initial.run_file, followed back while the files exist), each on its own clock with the time
/// since rest of its t = 0, so one V_L(t) from rest can be drawn from the export alone.
void copy_history(hid_t src, hid_t dst) {
  auto link = read_continuation(src);
  if (!link || h5::exists(dst, "history")) return; // a re-export copied the first one's
  h5::Handle hg = h5::create_group(dst, "history");
  int k = 0;
  std::string missing;
  while (link) {
    std::error_code ec;
    if (!fs::is_regular_file(link->path, ec)) {
      missing = link->path;
      break;
    }
    h5::Handle f = h5::open_file(link->path, false);
    auto before = read_continuation(f.id());
    h5::Handle g = h5::create_group(hg.id(), "source" + std::to_string(++k));
    h5::attr(g.id(), "run_file", link->path);
    h5::attr(g.id(), "state", link->state);
    h5::attr(g.id(), "angle_deg", link->angle_deg);
    h5::attr(g.id(), "stiffness", link->stiffness);
    h5::attr(g.id(), "time_offset", before ? before->time_offset : 0.0);
    h5::attr(g.id(), "continued_at", link->time);
    if (h5::exists(f.id(), "observables/V_L/time")) {
      h5::write(g.id(), "time", h5::read<double>(f.id(), "observables/V_L/time"));
      h5::write(g.id(), "V_L", h5::read<double>(f.id(), "observables/V_L/value"));
    }
    link = std::move(before);
  }
  h5::attr(hg.id(), "sources", static_cast<long long>(k));
  h5::attr(hg.id(), "missing", missing);
}

bool same(double a, double b) {
  return a == b || (std::isnan(a) && std::isnan(b));
}

/// The regime of a finished run classified again with this build's criteria (regime.hpp), from
/// what the file stores: the summary scalars (steady, max_vorticity, skewness, layering index,
/// width) and two fields (phi_smoothed for the core, streamfunction for the rolls). Refuses
/// (reproduced = false) unless the core and the roll centres found again equal the ones the run
/// wrote, so a label is only replaced when its inputs are known to be the run's own.
RegimeCheck classify_again(hid_t file) {
  RegimeCheck c;
  if (!h5::exists(file, "summary")) return c;
  h5::Handle sg = h5::open_group(file, "summary");
  h5::read_attr(sg.id(), "regime", c.before);
  c.after = c.before;
  long long steady = 0;
  double core_z = 0, core_base = 0, centres = 0;
  diag::RegimeInputs in;
  if (!h5::read_attr(sg.id(), "steady", steady) || !steady) {
    c.note = "nothing to classify";
    return c;
  }
  in.steady = true;
  h5::read_attr(sg.id(), "V_L", in.v_l);
  if (diag::classify_regime(in) == "arrested") {
    c.after = "arrested";
    c.reproduced = true;
    c.note = c.after == c.before ? "same label" : "relabelled";
    return c;
  }
  const bool scalars = h5::read_attr(sg.id(), "max_vorticity", in.max_vorticity) &&
                       h5::read_attr(sg.id(), "layering_index", in.layering_index) &&
                       h5::read_attr(sg.id(), "width", in.width) &&
                       h5::read_attr(sg.id(), "core_z", core_z) &&
                       h5::read_attr(sg.id(), "core_phi_base", core_base) &&
                       h5::read_attr(sg.id(), "roll_centre_distance", centres);
  if (!scalars || !h5::exists(file, "fields/phi_smoothed") ||
      !h5::exists(file, "fields/streamfunction")) {
    c.note = "the run measured no order parameters or fields: label kept";
    return c;
  }
  h5::Handle fg = h5::open_group(file, "fields");
  diag::Grid g;
  long long periodic = 0;
  h5::read_attr(fg.id(), "periodic_y", periodic);
  g.periodic_y = periodic != 0;
  h5::read_attr(fg.id(), "length", g.length);
  h5::read_attr(fg.id(), "width", g.width);
  h5::read_attr(fg.id(), "dy", g.y.h);
  h5::read_attr(fg.id(), "dz", g.z.h);
  const auto y = h5::read<double>(fg.id(), "y"), z = h5::read<double>(fg.id(), "z");
  g.y.n = y.size();
  g.z.n = z.size();
  bool centred = g.y.n > 0 && g.z.n > 0;
  for (std::size_t j = 0; centred && j < y.size(); ++j)
    centred = std::abs(y[j] - g.y.centre(j)) <= 1e-9 * g.width;
  for (std::size_t k = 0; centred && k < z.size(); ++k)
    centred = std::abs(z[k] - g.z.centre(k)) <= 1e-9 * g.z.extent();
  std::vector<hsize_t> d1, d2;
  const auto phi_s = h5::read<double>(fg.id(), "phi_smoothed", &d1);
  diag::RollAnalysis rolls;
  rolls.streamfunction = h5::read<double>(fg.id(), "streamfunction", &d2);
  const std::vector<hsize_t> shape{g.z.n, g.y.n};
  if (!centred || d1 != shape || d2 != shape) {
    c.note = "the fields' grid does not start at 0 with the stored spacing: label kept";
    return c;
  }
  in.steady = true;
  in.core = diag::find_core(g, phi_s);
  diag::locate_rolls(g, rolls);
  in.roll_centre_distance = rolls.roll_centre_distance;
  in.roll_sense = rolls.roll_sense;
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  in.skewness_std = in.skewness_mean = kNaN;
  if (!g.periodic_y) {
    h5::read_attr(sg.id(), "skewness_std", in.skewness_std);
    h5::read_attr(sg.id(), "skewness_mean", in.skewness_mean);
  }
  c.reproduced = same(in.core.z, core_z) && same(in.core.phi_base, core_base) &&
                 same(in.roll_centre_distance, centres);
  if (!c.reproduced) {
    c.note = "core or roll centres found again differ from the run's: label kept";
    return c;
  }
  c.after = diag::classify_regime(in);
  c.note = c.after == c.before ? "same label" : "relabelled";
  return c;
}

/// z_cm, the grains' mean height over the averaging window, with a batch-means standard error
/// (10 batches): the first moment of the weight that loads the side walls (lambda = 2 K z_cm / W,
/// docs/diagnostics.md). From /observables/mean_height and /run@average_start, average_end, so
/// runs made before the scalar existed get it too. Written only when absent and computable.
void write_centre_of_mass(hid_t src, hid_t dst) {
  h5::Handle sg = h5::open_group(dst, "summary");
  double have = 0, t0 = 0, t1 = 0;
  if (h5::read_attr(sg.id(), "z_cm", have) || !h5::exists(src, "run") ||
      !h5::exists(src, "observables/mean_height/time"))
    return;
  h5::Handle rg = h5::open_group(src, "run");
  if (!h5::read_attr(rg.id(), "average_start", t0) || !h5::read_attr(rg.id(), "average_end", t1))
    return;
  const auto t = h5::read<double>(src, "observables/mean_height/time", nullptr, 1);
  const auto v = h5::read<double>(src, "observables/mean_height/value", nullptr, 1);
  if (t.size() != v.size()) return;
  std::vector<double> w;
  for (std::size_t i = 0; i < t.size(); ++i)
    if (t[i] >= t0 && t[i] <= t1 && std::isfinite(v[i])) w.push_back(v[i]);
  constexpr std::size_t kBatches = 10;
  if (w.size() < 2 * kBatches) return;
  double mean = 0;
  for (double x : w) mean += x;
  mean /= double(w.size());
  double ss = 0;
  const std::size_t per = w.size() / kBatches;
  for (std::size_t b = 0; b < kBatches; ++b) {
    double m = 0;
    for (std::size_t i = b * per; i < (b + 1) * per; ++i) m += w[i];
    m /= double(per);
    ss += (m - mean) * (m - mean);
  }
  h5::attr(sg.id(), "z_cm", mean);
  h5::attr(sg.id(), "z_cm_stderr", std::sqrt(ss / double(kBatches - 1) / double(kBatches)));
}

void write_regime(hid_t file, const RegimeCheck& c) {
  h5::Handle sg = h5::open_group(file, "summary");
  if (c.after != c.before) {
    std::string first;
    if (!h5::read_attr(sg.id(), "regime_at_run", first))
      h5::attr(sg.id(), "regime_at_run", c.before);
    H5Adelete(sg.id(), "regime");
    h5::attr(sg.id(), "regime", c.after);
  }
  // A label this export cannot reproduce (e.g. from float32 fields of an earlier export) keeps
  // the name of whatever classified it.
  std::string earlier;
  if (!c.reproduced && h5::read_attr(sg.id(), "regime_classified_by", earlier)) return;
  H5Adelete(sg.id(), "regime_classified_by");
  h5::attr(sg.id(), "regime_classified_by",
           std::string(c.reproduced ? "export, chute " : "run, kept by export, chute ") + kVersion +
               " (" + kGitVersion + ")");
}

} // namespace

const std::vector<std::string>& default_export_fields() {
  static const std::vector<std::string> names = {
      "phi", "phi_smoothed", "vx", "vy", "vz", "T", "vorticity", "streamfunction"};
  return names;
}

ExportReport export_run(const std::string& in, const std::string& out,
                        const ExportOptions& options) {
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
  FieldPlan plan;
  RegimeCheck regime;
  bool lossless = true;
  try {
    h5::Quiet quiet;
    h5::Handle src = h5::open_file(in, false);
    plan = plan_fields(src.id(), in, options); // bad field names fail before anything is written
    plan.float32 = options.float32_fields;
    h5::Handle dst = h5::create_file(tmp);
    { // attributes live on the root group, not on the file handle
      h5::Handle a = h5::open_group(src.id(), "/"), b = h5::open_group(dst.id(), "/");
      copy_attributes(a.id(), b.id());
    }
    std::exception_ptr error;
    copy_group(src.id(), Walk{dst.id(), options.deflate_level, options.keep_particles, true, &plan,
                              &error, &lossless});
    copy_history(src.id(), dst.id());
    if (h5::exists(dst.id(), "summary")) {
      regime = classify_again(src.id());
      write_regime(dst.id(), regime);
      write_centre_of_mass(src.id(), dst.id());
    }
    h5::Handle pv = h5::exists(dst.id(), "provenance") ? h5::open_group(dst.id(), "provenance")
                                                       : h5::create_group(dst.id(), "provenance");
    // A re-export (of a summary) keeps where the first export came from.
    std::string first_from, first_command;
    if (h5::read_attr(pv.id(), "exported_from", first_from) &&
        !h5::exists(pv.id(), "original_exported_from")) {
      h5::read_attr(pv.id(), "export_command", first_command);
      h5::attr(pv.id(), "original_exported_from", first_from);
      h5::attr(pv.id(), "original_export_command", first_command);
    }
    long long exports = 0;
    h5::read_attr(pv.id(), "exports", exports);
    if (exports == 0 && !first_from.empty()) exports = 1;
    h5::attr(pv.id(), "exports", exports + 1);
    H5Adelete(pv.id(), "exported_from");
    H5Adelete(pv.id(), "export_command");
    h5::attr(pv.id(), "exported_from", fs::absolute(in).string());
    h5::attr(pv.id(), "export_command", command_line());
    h5::attr(pv.id(), "export_code_version", std::string(kVersion) + " (" + kGitVersion + ")");
    H5Adelete(dst.id(), "chute_content");
    h5::attr(dst.id(), "chute_content",
             options.keep_particles ? "export without checkpoint" : "summary export");
  } catch (...) {
    std::error_code ignore;
    fs::remove(tmp, ignore);
    throw;
  }
  std::error_code ec;
  fs::rename(tmp, out, ec);
  if (ec) throw RunError("cannot rename '" + tmp + "' to '" + out + "': " + ec.message());
  runfile::read_run_summary(out); // the copy must read back like the original

  ExportReport r;
  r.kept_fields.assign(plan.keep.begin(), plan.keep.end());
  r.dropped_fields.assign(plan.dropped.begin(), plan.dropped.end());
  r.n_z_original = plan.n_z_original;
  r.n_z = plan.n_z_keep;
  r.z_max_original = plan.z_max_original;
  r.z_max = plan.z_max_keep;
  r.crop_lossless = lossless;
  r.regime = regime;
  return r;
}

} // namespace chute::dem::io
