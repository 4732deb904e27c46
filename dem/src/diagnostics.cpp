// The run's diagnostics (paper, secs. 3-6): one object the run driver samples during the
// averaging window. Each observable lives in its own file (diag_*.cpp); this one keeps the
// accumulators, the blocks for the error bars, checkpoints, the summary and the HDF5 output.
//
// Accumulators: `total_` holds sums over all samples (named flat arrays, see Sums); `blocks_`
// holds the same sums for contiguous blocks of samples, only for the quantities that feed the
// field-derived scalars (vol, mass, jy, jz, vol_z, touching-grain bins). When 16 blocks are
// full they are merged pairwise (8 blocks of twice the size), so 8-16 blocks always cover the
// window, whatever its length. `series_` holds per-sample scalars (forces, touching grains,
// V_L, S, holdup), block-averaged at the end.
//
// A block's sums are rounded to float32 when it completes (and again when two are merged), in
// memory, so the checkpoint stores completed blocks as float32 without losing a bit and a
// resumed run equals an uninterrupted one. Blocks only feed the jackknife, total - block, and
// the totals stay float64: the rounding (2^-24 of a block, 1/8-1/16 of the total) moves an
// error bar in its ~5th significant digit (docs/runs.md), the values not at all.
#include "chute/dem/diagnostics/diagnostics.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "chute/common/error.hpp"
#include "chute/dem/diagnostics/boundaries.hpp"
#include "chute/dem/diagnostics/coarse_graining.hpp"
#include "chute/dem/diagnostics/estimators.hpp"
#include "chute/dem/diagnostics/h5io.hpp"
#include "chute/dem/diagnostics/layering.hpp"
#include "chute/dem/diagnostics/profiles.hpp"
#include "chute/dem/diagnostics/regime.hpp"
#include "chute/dem/diagnostics/skewness.hpp"
#include "chute/dem/diagnostics/vorticity.hpp"
#include "chute/dem/units.hpp"

namespace chute::dem {

using namespace diag;

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr std::size_t kMaxBlocks = 16;
constexpr long long kStateVersion = 1;
/// Deflate level of the completed blocks in a checkpoint (bench/results/2026-12-22-file-size.md).
constexpr int kBlockDeflate = 1;
const char* const kK[6] = {"kxx", "kxy", "kxz", "kyy", "kyz", "kzz"};
const char* const kS[9] = {"sxx", "sxy", "sxz", "syx", "syy", "syz", "szx", "szy", "szz"};
const char* const kComp[9] = {"xx", "xy", "xz", "yx", "yy", "yz", "zx", "zy", "zz"};

/// The normalised cross-section densities needed by max phi and the rolls, from sums.
struct Dens {
  std::vector<double> phi, rho, jy, jz;
};
Dens densities(const Grid& g, const Sums& s, std::size_t samples) {
  Dens d;
  const double norm = 1.0 / (static_cast<double>(samples) * g.length * g.y.h * g.z.h);
  auto take = [&](const char* k, std::vector<double>& out) {
    auto it = s.find(k);
    if (it == s.end()) return;
    out = it->second;
    for (double& v : out) v *= norm;
  };
  take("vol", d.phi);
  take("mass", d.rho);
  take("jy", d.jy);
  take("jz", d.jz);
  return d;
}
} // namespace

struct Diagnostics::Impl {
  Scene scene;
  bool fields = false, profiles = false, order = false, boundaries = false;
  bool cg = false, contacts = false, slab = false;
  Grid grid;
  CoarseGrainer grainer;
  Sums total;
  Series series;
  std::vector<Block> blocks;
  std::size_t block_size = 1, samples = 0, contact_samples = 0;

  explicit Impl(const Scene& s) : scene(s) {
    fields = s.wants("fields");
    profiles = s.wants("profiles");
    order = s.wants("order");
    boundaries = s.wants("boundaries");
    cg = fields || profiles || order;
    contacts = fields;
    slab = profiles || order;
    grid = make_grid(s);
    grainer = CoarseGrainer(grid, Kernel1D(s.cg_kernel == "gaussian", s.cg_width, s.cg_cutoff));
    allocate(total, false);
  }

  /// Creates the arrays of a Sums (block = only the block-tracked ones).
  void allocate(Sums& s, bool block) const {
    const std::size_t n = grid.cells();
    if (cg) {
      for (const char* k : {"vol", "mass", "jy", "jz"}) s[k].assign(n, 0.0);
      if (!block) {
        s["jx"].assign(n, 0.0);
        for (const char* k : kK) s[k].assign(n, 0.0);
        if (contacts)
          for (const char* k : kS) s[k].assign(n, 0.0);
      }
    }
    if (slab) {
      s["vol_z"].assign(grid.z.n, 0.0);
      if (!block) s["vol_y"].assign(grid.y.n, 0.0);
    }
  }

  Block& current_block() {
    if (blocks.empty() || blocks.back().samples == block_size) {
      if (blocks.size() == kMaxBlocks) {
        std::vector<Block> merged(kMaxBlocks / 2);
        for (std::size_t b = 0; b < kMaxBlocks / 2; ++b) {
          merged[b] = std::move(blocks[2 * b]);
          add_sums(merged[b].sums, blocks[2 * b + 1].sums);
          merged[b].samples += blocks[2 * b + 1].samples;
          round_to_float(merged[b].sums);
        }
        blocks = std::move(merged);
        block_size *= 2;
      }
      blocks.emplace_back();
      allocate(blocks.back().sums, true);
    }
    return blocks.back();
  }

  void sample(const Simulation& sim, const StepTally& tally,
              const std::vector<ContactRecord>* rec) {
    const Particles& p = sim.particles();
    Block& blk = current_block();
    ++samples;
    ++blk.samples;
    series["time"].push_back(sim.time());
    series["V_L"].push_back(sim.mean_velocity_x());
    if (cg) {
      auto targets = [&](Sums& s, bool block) {
        CgTargets t;
        t.vol = s["vol"].data();
        t.mass = s["mass"].data();
        t.j = {block ? nullptr : s["jx"].data(), s["jy"].data(), s["jz"].data()};
        if (!block)
          for (int q = 0; q < 6; ++q) t.k[q] = s[kK[q]].data();
        return t;
      };
      grainer.add_particles(p, {targets(total, false), targets(blk.sums, true)});
      if (contacts && rec) {
        std::array<double*, 9> st{};
        for (int a = 0; a < 9; ++a) st[a] = total[kS[a]].data();
        grainer.add_contacts(*rec, st);
        ++contact_samples;
      }
    }
    if (slab) {
      std::vector<double> vz(grid.z.n, 0.0), vy(grid.y.n, 0.0);
      add_slab_volumes(grid, p, vz.data(), vy.data());
      double vol = 0;
      for (std::size_t k = 0; k < vz.size(); ++k) {
        total["vol_z"][k] += vz[k];
        blk.sums["vol_z"][k] += vz[k];
        vol += vz[k];
      }
      for (std::size_t j = 0; j < vy.size(); ++j) total["vol_y"][j] += vy[j];
      series["holdup"].push_back(vol / (grid.length * grid.width));
      std::vector<double> y(grid.y.n);
      for (std::size_t j = 0; j < y.size(); ++j) y[j] = grid.y.centre(j);
      series["skewness"].push_back(grid.periodic_y ? kNaN : skewness(y, vy));
    }
    if (boundaries) add_boundary_sample(grid, p, tally, series, {&total, &blk.sums});
    if (blk.samples == block_size) round_to_float(blk.sums);
  }

  /// The window sums with the contact stress rescaled when some samples came without records.
  Sums field_sums() const {
    Sums s = total;
    if (contacts && contact_samples > 0 && contact_samples != samples)
      for (const char* k : kS)
        for (double& v : s[k]) v *= static_cast<double>(samples) / contact_samples;
    if (contacts && contact_samples == 0)
      for (const char* k : kS) s.erase(k);
    return s;
  }
};

Diagnostics::Diagnostics(const Scene& scene) : impl_(std::make_unique<Impl>(scene)) {}
Diagnostics::~Diagnostics() = default;
Diagnostics::Diagnostics(Diagnostics&&) noexcept = default;
Diagnostics& Diagnostics::operator=(Diagnostics&&) noexcept = default;

bool Diagnostics::needs_records() const noexcept {
  return impl_->contacts;
}

void Diagnostics::sample(const Simulation& sim, const StepTally& tally,
                         const std::vector<ContactRecord>* records) {
  impl_->sample(sim, tally, records);
}

std::size_t Diagnostics::sample_count() const noexcept {
  return impl_->samples;
}

void Diagnostics::finalize(const Simulation& sim, runfile::RunSummary& summary) const {
  const Impl& d = *impl_;
  if (d.samples == 0) return;
  const Grid& g = d.grid;
  const Particles& p = sim.particles();
  double mass = 0, vol = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    mass += p.m[i];
    vol += kPi / 6.0 * 8.0 * p.r[i] * p.r[i] * p.r[i];
  }
  auto& sc = summary.scalars;
  auto series = [&](const char* k) -> const std::vector<double>* {
    auto it = d.series.find(k);
    return it == d.series.end() ? nullptr : &it->second;
  };
  sc["V_L"] = mean_of(*series("V_L"));
  Core core;
  RollAnalysis rolls;
  if (d.cg) {
    const Sums fs = d.field_sums();
    const CrossSection f = cross_section(g, fs, d.samples);
    const Dens all = densities(g, fs, d.samples);
    core = find_core(g, box_smooth(g, all.phi));
    rolls = analyse_rolls(g, all.rho, all.jy, all.jz, all.phi);
    if (d.profiles) {
      const Profiles pr = make_profiles(g, f, d.total.at("vol_z"), d.total.at("vol_y"), d.samples);
      summary.profiles["y"] = pr.y;
      summary.profiles["phi_y"] = pr.phi_y;
      summary.profiles["vx_y"] = pr.vx_y;
      summary.profiles["T_y"] = pr.T_y;
      summary.profiles["z"] = pr.z;
      summary.profiles["phi_z"] = pr.phi_z;
      summary.profiles["vx_z"] = pr.vx_z;
      summary.profiles["T_z"] = pr.T_z;
    }
    if (d.order) {
      sc["max_packing"] = jackknife(fs, d.samples, d.blocks, [&](const Sums& s, std::size_t n) {
        const Dens x = densities(g, s, n);
        return find_core(g, box_smooth(g, x.phi)).phi_max;
      });
      sc["max_vorticity"] = jackknife(fs, d.samples, d.blocks, [&](const Sums& s, std::size_t n) {
        const Dens x = densities(g, s, n);
        return analyse_rolls(g, x.rho, x.jy, x.jz, x.phi).max_vorticity;
      });
      sc["core_z"] = {core.z, kNaN};
      sc["core_phi_base"] = {core.phi_base, kNaN};
      sc["roll_centre_distance"] = {rolls.roll_centre_distance, kNaN};
    }
  }
  if (d.slab) {
    if (auto* h = series("holdup")) sc["holdup_check"] = mean_of(*h);
    if (d.order) {
      sc["layering_index"] =
          jackknife(d.total, d.samples, d.blocks, [&](const Sums& s, std::size_t n) {
            const auto phi = phi_z_from_volumes(g, s.at("vol_z"), n);
            std::vector<double> z(g.z.n);
            for (std::size_t k = 0; k < z.size(); ++k) z[k] = g.z.centre(k);
            return layering_index(z, phi, g.z.h).index;
          });
      if (!g.periodic_y) {
        sc["skewness_mean"] = mean_of(*series("skewness"));
        sc["skewness_std"] = std_of(*series("skewness"));
      }
    }
  }
  if (d.boundaries) {
    BoundaryContext ctx{mass, vol / (g.length * g.width), d.scene.angle, !g.periodic_y};
    boundary_scalars(ctx, d.series, d.total, d.samples, d.blocks, sc);
  }
  if (summary.steady) {
    RegimeInputs in;
    in.steady = true;
    if (auto it = summary.scalars.find("V_L"); it != summary.scalars.end())
      in.v_l = it->second.value;
    if (classify_regime(in) == "arrested") {
      summary.regime = "arrested";
    } else if (d.order && d.cg) {
      in.core = core;
      in.max_vorticity = sc["max_vorticity"].value;
      in.roll_centre_distance = rolls.roll_centre_distance;
      in.roll_sense = rolls.roll_sense;
      in.skewness_std = g.periodic_y ? kNaN : sc["skewness_std"].value;
      in.skewness_mean = g.periodic_y ? kNaN : sc["skewness_mean"].value;
      in.layering_index = sc["layering_index"].value;
      in.width = g.width;
      summary.regime = classify_regime(in);
    } else {
      summary.regime = "unclassified"; // steady, but "order" was not asked for
    }
  }
}

void Diagnostics::write_hdf5(long long file_id) const {
  const Impl& d = *impl_;
  const hid_t file = static_cast<hid_t>(file_id);
  const Grid& g = d.grid;
  if (d.cg && d.samples > 0) {
    h5::Handle fg = h5::fresh_group(file, "fields");
    h5::attr(fg.get(), "samples", static_cast<long long>(d.samples));
    h5::attr(fg.get(), "kernel", d.scene.cg_kernel);
    h5::attr(fg.get(), "cg_width", d.scene.cg_width);
    h5::attr(fg.get(), "cg_cutoff", d.scene.cg_cutoff);
    h5::attr(fg.get(), "dy", g.y.h);
    h5::attr(fg.get(), "dz", g.z.h);
    h5::attr(fg.get(), "length", g.length);
    h5::attr(fg.get(), "width", g.width);
    h5::attr(fg.get(), "periodic_y", static_cast<long long>(g.periodic_y));
    h5::attr(fg.get(), "layout",
             std::string("2-D datasets are [z][y]: rows z (n_z), columns y (n_y), cell centres"));
    std::vector<double> y(g.y.n), z(g.z.n);
    for (std::size_t j = 0; j < y.size(); ++j) y[j] = g.y.centre(j);
    for (std::size_t k = 0; k < z.size(); ++k) z[k] = g.z.centre(k);
    h5::write(fg.get(), "y", y);
    h5::write(fg.get(), "z", z);
    const Sums fs = d.field_sums();
    const CrossSection f = cross_section(g, fs, d.samples);
    const std::size_t R = g.z.n, C = g.y.n;
    auto put = [&](const std::string& name, const std::vector<double>& v) {
      h5::write(fg.get(), name, v, R, C);
    };
    put("phi", f.phi);
    put("rho", f.rho);
    put("vx", f.vx);
    put("vy", f.vy);
    put("vz", f.vz);
    const char* tn[6] = {"Txx", "Txy", "Txz", "Tyy", "Tyz", "Tzz"};
    for (int q = 0; q < 6; ++q) put(tn[q], f.T[q]);
    put("T", f.Ttr);
    if (f.has_stress)
      for (int a = 0; a < 9; ++a) {
        put(std::string("stress_") + kComp[a], f.stress[a]);
        put(std::string("stress_contact_") + kComp[a], f.stress_contact[a]);
      }
    const Dens all = densities(g, fs, d.samples);
    const RollAnalysis r = analyse_rolls(g, all.rho, all.jy, all.jz, all.phi);
    put("vorticity", r.vorticity);
    put("streamfunction", r.streamfunction);
    put("phi_smoothed", box_smooth(g, all.phi));
  }
  h5::Handle dg = h5::fresh_group(file, "diagnostics");
  h5::attr(dg.get(), "samples", static_cast<long long>(d.samples));
  if (d.series.count("skewness")) {
    h5::Handle sg = h5::fresh_group(dg.get(), "skewness");
    h5::write(sg.get(), "time", d.series.at("time"));
    h5::write(sg.get(), "value", d.series.at("skewness"));
  }
  h5::Handle ser = h5::fresh_group(dg.get(), "series");
  for (const auto& [k, v] : d.series) h5::write(ser.get(), k, v);
}

void Diagnostics::save(long long group_id) const {
  const Impl& d = *impl_;
  const hid_t grp = static_cast<hid_t>(group_id);
  h5::attr(grp, "diagnostics_state_version", kStateVersion);
  h5::attr(grp, "samples", static_cast<long long>(d.samples));
  h5::attr(grp, "contact_samples", static_cast<long long>(d.contact_samples));
  h5::attr(grp, "block_size", static_cast<long long>(d.block_size));
  h5::attr(grp, "blocks", static_cast<long long>(d.blocks.size()));
  h5::attr(grp, "grid_ny", static_cast<long long>(d.grid.y.n));
  h5::attr(grp, "grid_nz", static_cast<long long>(d.grid.z.n));
  {
    h5::Handle t = h5::fresh_group(grp, "total");
    for (const auto& [k, v] : d.total) h5::write(t.get(), k, v);
  }
  {
    h5::Handle s = h5::fresh_group(grp, "series");
    for (const auto& [k, v] : d.series) h5::write(s.get(), k, v);
  }
  for (std::size_t b = 0; b < d.blocks.size(); ++b) {
    h5::Handle bg = h5::fresh_group(grp, "block_" + std::to_string(b));
    h5::attr(bg.get(), "samples", static_cast<long long>(d.blocks[b].samples));
    // A completed block is float32 already (round_to_float); write_compact stores float32
    // only where that loses nothing, so a block of an older run stays float64.
    for (const auto& [k, v] : d.blocks[b].sums) h5::write_compact(bg.get(), k, v, kBlockDeflate);
  }
}

void Diagnostics::load(long long group_id) {
  Impl& d = *impl_;
  const hid_t grp = static_cast<hid_t>(group_id);
  if (h5::attr_ll(grp, "diagnostics_state_version") != kStateVersion)
    throw InputError("checkpoint diagnostics: unsupported diagnostics_state_version");
  if (h5::attr_ll(grp, "grid_ny") != static_cast<long long>(d.grid.y.n) ||
      h5::attr_ll(grp, "grid_nz") != static_cast<long long>(d.grid.z.n))
    throw InputError("checkpoint diagnostics: the field grid differs from the scene's "
                     "(output.field_dy / field_dz / field_zmax changed?)");
  auto read_group = [](hid_t parent, const std::string& name) {
    Sums s;
    h5::Handle g = h5::open_group(parent, name);
    for (const std::string& k : h5::list(g.get())) s[k] = h5::read(g.get(), k);
    return s;
  };
  Sums total = read_group(grp, "total");
  for (const auto& [k, v] : d.total)
    if (!total.count(k) || total[k].size() != v.size())
      throw InputError("checkpoint diagnostics: accumulator " + k +
                       " missing or of another size "
                       "(output.diagnostics changed?)");
  d.total = std::move(total);
  d.series = read_group(grp, "series");
  d.samples = static_cast<std::size_t>(h5::attr_ll(grp, "samples"));
  d.contact_samples = static_cast<std::size_t>(h5::attr_ll(grp, "contact_samples"));
  d.block_size = static_cast<std::size_t>(h5::attr_ll(grp, "block_size"));
  const auto nb = static_cast<std::size_t>(h5::attr_ll(grp, "blocks"));
  d.blocks.assign(nb, Block{});
  for (std::size_t b = 0; b < nb; ++b) {
    const std::string name = "block_" + std::to_string(b);
    d.blocks[b].sums = read_group(grp, name);
    h5::Handle bg = h5::open_group(grp, name);
    d.blocks[b].samples = static_cast<std::size_t>(h5::attr_ll(bg.get(), "samples"));
  }
}

} // namespace chute::dem
