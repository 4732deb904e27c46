// Engine state <-> HDF5 group (see chute/dem/io/checkpoint.hpp).
#include "chute/dem/io/checkpoint.hpp"

#include <numeric>
#include <string>

#include "chute/common/error.hpp"
#include "chute/dem/io/h5.hpp"
#include "chute/dem/spatial_order.hpp"

namespace chute::dem::io {
namespace {

static_assert(sizeof(Vec3) == 3 * sizeof(double), "Vec3 must be three packed doubles");

void put_vec3(hid_t g, const std::string& name, const std::vector<Vec3>& v) {
  h5::write(g, name, reinterpret_cast<const double*>(v.data()), {hsize_t(v.size()), 3});
}

std::vector<Vec3> get_vec3(hid_t g, const std::string& name, std::size_t expect,
                           bool allow_empty = false) {
  std::vector<hsize_t> dims;
  auto flat = h5::read<double>(g, name, &dims);
  const std::size_t rows = dims.empty() ? 0 : dims[0];
  if ((dims.size() != 2 || dims[1] != 3 || rows != expect) && !(allow_empty && flat.empty()))
    throw InputError("checkpoint dataset '" + name + "' has the wrong shape (expected " +
                     std::to_string(expect) + " x 3; damaged checkpoint)");
  std::vector<Vec3> out(rows);
  for (std::size_t i = 0; i < rows; ++i) out[i] = {flat[3 * i], flat[3 * i + 1], flat[3 * i + 2]};
  return out;
}

template <class T>
std::vector<T> get_n(hid_t g, const std::string& name, std::size_t expect) {
  auto v = h5::read<T>(g, name);
  if (v.size() != expect)
    throw InputError("checkpoint dataset '" + name + "' has " + std::to_string(v.size()) +
                     " values, expected " + std::to_string(expect) + " (damaged checkpoint)");
  return v;
}

} // namespace

void save_engine_state(hid_t g, const EngineState& s) {
  const Particles& p = s.particles;
  h5::attr(g, "step", static_cast<long long>(s.step));
  h5::attr(g, "time", s.time);
  h5::attr(g, "grains", static_cast<long long>(p.size()));
  put_vec3(g, "x", p.x);
  put_vec3(g, "v", p.v);
  put_vec3(g, "w", p.w);
  put_vec3(g, "f", p.f);
  put_vec3(g, "t", p.t);
  h5::write(g, "r", p.r);
  h5::write(g, "m", p.m);
  h5::write(g, "inv_m", p.inv_m);
  h5::write(g, "inv_i", p.inv_i);
  h5::write(g, "id", p.id);
  h5::write(g, "img_x", p.img_x);
  h5::write(g, "img_y", p.img_y);

  const NeighbourList& nl = s.list;
  h5::Handle lg = h5::create_group(g, "list");
  h5::attr(lg.id(), "skin", nl.skin);
  h5::attr(lg.id(), "rebuild_count", static_cast<long long>(nl.rebuild_count));
  h5::write(lg.id(), "offsets", nl.offsets);
  std::vector<std::uint32_t> ej(nl.entries.size());
  std::vector<std::int32_t> es(4 * nl.entries.size());
  for (std::size_t e = 0; e < nl.entries.size(); ++e) {
    const PairEntry& en = nl.entries[e];
    ej[e] = en.j;
    es[4 * e] = en.sx, es[4 * e + 1] = en.sy, es[4 * e + 2] = en.kx, es[4 * e + 3] = en.ky;
  }
  h5::write(lg.id(), "j", ej);
  h5::write(lg.id(), "images", es.data(), {hsize_t(nl.entries.size()), 4}); // sx, sy, kx, ky
  put_vec3(lg.id(), "history", nl.history);
  put_vec3(lg.id(), "x_at_rebuild", nl.x_at_rebuild);
  h5::attr(lg.id(), "drift_columns", static_cast<long long>(nl.drift_columns));
  // The walls' lists with their springs (wall_list.hpp): grain numbers ascending, one spring
  // each (none without history).
  for (int w = 0; w < 3; ++w) {
    h5::Handle wg = h5::create_group(g, "wall_list_" + std::to_string(w));
    h5::write(wg.id(), "grain", s.walls.grain[w]);
    put_vec3(wg.id(), "spring", s.walls.spring[w]);
  }
}

EngineState load_engine_state(hid_t g) {
  EngineState s;
  long long step = 0, n = 0;
  if (!h5::read_attr(g, "step", step) || !h5::read_attr(g, "time", s.time) ||
      !h5::read_attr(g, "grains", n) || step < 0 || n <= 0)
    throw InputError("the checkpoint has no step, time or grain count (damaged checkpoint)");
  s.step = static_cast<std::uint64_t>(step);
  const auto N = static_cast<std::size_t>(n);
  Particles& p = s.particles;
  p.x = get_vec3(g, "x", N);
  p.v = get_vec3(g, "v", N);
  p.w = get_vec3(g, "w", N);
  p.f = get_vec3(g, "f", N);
  p.t = get_vec3(g, "t", N);
  p.r = get_n<double>(g, "r", N);
  p.m = get_n<double>(g, "m", N);
  p.inv_m = get_n<double>(g, "inv_m", N);
  p.inv_i = get_n<double>(g, "inv_i", N);
  p.id = get_n<std::int64_t>(g, "id", N);
  p.img_x = get_n<std::int32_t>(g, "img_x", N);
  p.img_y = get_n<std::int32_t>(g, "img_y", N);

  h5::Handle lg = h5::open_group(g, "list");
  NeighbourList& nl = s.list;
  long long rc = 0;
  if (!h5::read_attr(lg.id(), "skin", nl.skin) || !h5::read_attr(lg.id(), "rebuild_count", rc))
    throw InputError("the checkpoint's neighbour list has no skin or rebuild count");
  nl.rebuild_count = static_cast<std::uint64_t>(rc);
  nl.offsets = get_n<std::uint32_t>(lg.id(), "offsets", N + 1);
  // The offsets start at 0 and never decrease, checked before anything is indexed by them.
  const std::string disorder = "the checkpoint's neighbour list has offsets out of order: ";
  if (nl.offsets[0] != 0)
    throw InputError(disorder + "offsets[0] = " + std::to_string(nl.offsets[0]) +
                     ", expected 0 (damaged checkpoint)");
  for (std::size_t i = 0; i < N; ++i)
    if (nl.offsets[i] > nl.offsets[i + 1])
      throw InputError(disorder + "offsets[" + std::to_string(i) +
                       "] = " + std::to_string(nl.offsets[i]) + " > offsets[" +
                       std::to_string(i + 1) + "] = " + std::to_string(nl.offsets[i + 1]) +
                       ", expected non-decreasing (damaged checkpoint)");
  const std::size_t M = nl.offsets.back();
  auto ej = get_n<std::uint32_t>(lg.id(), "j", M);
  auto es = get_n<std::int32_t>(lg.id(), "images", 4 * M);
  nl.entries.resize(M);
  for (std::size_t e = 0; e < M; ++e) {
    if (ej[e] >= N) throw InputError("the checkpoint's neighbour list names a grain out of range");
    const std::int32_t sx = es[4 * e], sy = es[4 * e + 1], kx = es[4 * e + 2], ky = es[4 * e + 3];
    if (sx < -1 || sx > 1 || sy < -1 || sy > 1 || ky != static_cast<std::int16_t>(ky))
      throw InputError("the checkpoint's neighbour list has an image index out of range");
    PairEntry& en = nl.entries[e];
    en.j = ej[e];
    en.kx = kx;
    en.ky = static_cast<std::int16_t>(ky);
    en.sx = static_cast<std::int8_t>(sx);
    en.sy = static_cast<std::int8_t>(sy);
  }
  nl.history = get_vec3(lg.id(), "history", M, true);
  // Checkpoints written before the force loop ran up through memory list each pair by its
  // lower grain: such a list is turned round, springs and all (the run goes on with the same
  // contacts; its round-off follows the new order of summation).
  bool by_lower = false, by_higher = false;
  for (std::size_t i = 0; i < N; ++i) {
    for (std::uint32_t e = nl.offsets[i]; e < nl.offsets[i + 1]; ++e) {
      if (nl.entries[e].j == i)
        throw InputError("the checkpoint's neighbour list pairs a grain with itself (damaged)");
      (nl.entries[e].j > i ? by_lower : by_higher) = true;
    }
  }
  if (by_lower && by_higher)
    throw InputError("the checkpoint's neighbour list lists pairs from both grains (damaged)");
  if (by_lower) {
    std::vector<std::uint32_t> same(N);
    std::iota(same.begin(), same.end(), 0u);
    relabel_pairs(nl, same);
  }
  // Empty: the list is stale and the next step rebuilds it (a continuation at another skin,
  // checkpointed before its first step).
  nl.x_at_rebuild = get_vec3(lg.id(), "x_at_rebuild", N, true);
  long long columns = 1; // checkpoints before the cell criterion: one column until a rebuild
  h5::read_attr(lg.id(), "drift_columns", columns);
  if (columns < 1 || columns > kDriftColumns)
    throw InputError("the checkpoint's neighbour list has drift_columns = " +
                     std::to_string(columns) + "; allowed 1 to " + std::to_string(kDriftColumns));
  nl.drift_columns = static_cast<int>(columns);
  for (int w = 0; w < 3; ++w) {
    const std::string name = "wall_list_" + std::to_string(w);
    std::vector<std::uint32_t>& grain = s.walls.grain[w];
    std::vector<Vec3>& spring = s.walls.spring[w];
    if (h5::exists(g, name)) {
      h5::Handle wg = h5::open_group(g, name);
      grain = h5::read<std::uint32_t>(wg.id(), "grain");
      spring = get_vec3(wg.id(), "spring", grain.size(), true);
      for (std::size_t k = 0; k < grain.size(); ++k)
        if (grain[k] >= N || (k > 0 && grain[k] <= grain[k - 1]))
          throw InputError("the checkpoint's " + name +
                           " names a grain out of range or out of order (damaged checkpoint)");
    } else {
      // Checkpoints before the walls had lists hold one spring per grain and wall: the grains
      // with a spring are listed, and the first evaluation lists the rest (Simulation::
      // load_state, ThreadWork::walls_screened), carrying these.
      const auto dense = get_vec3(g, "wall_history_" + std::to_string(w), N, true);
      for (std::size_t i = 0; i < dense.size(); ++i)
        if (norm2(dense[i]) > 0) {
          grain.push_back(std::uint32_t(i));
          spring.push_back(dense[i]);
        }
    }
  }
  return s;
}

} // namespace chute::dem::io
