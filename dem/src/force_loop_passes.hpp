#pragma once
// The force loop's variants (ForceLoopImpl<Tangential, SideWalls, Uniform>): each block of
// grains in passes (find the touching entries and walls, load lanes, evaluate the law over all
// lanes, scatter the forces in the fixed order), the threads' ranges, and the closing half kick.
#include <omp.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <string>
#include <thread>
#include <vector>

#include "chute/dem/contact/contact_law.hpp"
#include "force_loop.hpp"

namespace chute::dem {

// The passes stay separate functions (called once per block, so the calls cost nothing) so a
// profiler shows each by name.
#define CHUTE_PASS __attribute__((noinline))
// The two contact-law passes are compiled three times, for SSE2 (any x86-64), AVX2 and AVX-512F,
// and the loader picks the widest the machine has (GCC function multiversioning). The results
// are the same bits in all three: the law uses only +, -, *, /, sqrt and selects, each exact in
// IEEE arithmetic, and -ffp-contract=off forbids fused multiply-adds (CMakeLists.txt).
// A -march=native build (CHUTE_NATIVE) already targets its machine and needs no clones.
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && !defined(CHUTE_NATIVE_BUILD)
#define CHUTE_LAW_PASS __attribute__((noinline, target_clones("default", "avx2", "avx512f")))
#else
#define CHUTE_LAW_PASS CHUTE_PASS
#endif

/// `Uniform`: every grain has the radius and mass of `grain` (uniform_grain()), so the loop
/// computes with those constants instead of loading r_i, r_j, m_i, m_j per contact, takes one
/// torque per pair (R_i = R_j), and needs no reduced-mass division. The constants are the very
/// values the loads would give, so the trajectories are the per-grain loop's, bit for bit.
template <class Tangential, bool SideWalls, bool Uniform>
class ForceLoopImpl final : public ForceLoop {
public:
  ForceLoopImpl(const ContactLaw<Tangential>& pair, const ContactLaw<Tangential>& wall,
                const UniformGrain& grain, std::string name)
      : pair_(pair), wall_(wall), grain_(grain), r_(grain.r), m_(grain.m), rs_(grain.r + grain.r),
        m_pair_(grain.m * grain.m / (grain.m + grain.m)), name_(std::move(name)) {}

  const char* name() const noexcept override { return name_.c_str(); }
  bool has_history() const noexcept override { return Tangential::kHasHistory; }
  bool has_torque() const noexcept override { return Tangential::kHasTorque; }
  const UniformGrain* grain() const noexcept override { return Uniform ? &grain_ : nullptr; }

  void compute(ForceLoopContext& ctx, StepTally* tally,
               std::vector<ContactRecord>* records) override {
    if (tally || records)
      run<true>(ctx, tally, records);
    else
      run<false>(ctx, nullptr, nullptr);
  }

private:
  struct Partial {
    std::array<Vec3, 3> wall_force{};
    std::size_t pair_contacts = 0, wall_contacts = 0;
    double max_overlap = 0, elastic = 0, dissipated = 0;
    std::vector<ContactRecord> records;
  };

  template <bool Measure>
  void run(ForceLoopContext& ctx, StepTally* tally, std::vector<ContactRecord>* records) {
    ThreadWork& work = ctx.work;
    const int nt = work.threads;
    // Measured sums per block, reduced in block order: the same bits for any thread count.
    std::vector<Partial> partial(Measure ? work.block_count() : 0);
    // The walls' lists, made for the rebuild positions after prepare(); beyond the drift they
    // allow (only with a forced rebuild interval), made for the positions of this evaluation,
    // and again at the next one.
    const bool far = !(ctx.transverse_drift <= 0.5 * ctx.state.list.skin);
    if (far || !work.walls_screened) make_wall_lists(ctx, far);
    // All entries, and the near list made from them; or the near list alone.
    const bool use_near = work.near_skin > 0;
    const bool full = !use_near || ctx.refresh_near || !work.near_valid;
    const Vec3* const x0 = ctx.state.list.x_at_rebuild.size() == ctx.state.particles.size()
                               ? ctx.state.list.x_at_rebuild.data()
                               : nullptr;
    const bool make_near = use_near && full && x0 && work.near_wanted();
    if (use_near && !full) work.near_used();
    // Whether the next evaluation holds a near list (the open drift gathers its bounds too).
    const bool near_next = full ? make_near : work.near_valid;
    double spread = 0; // largest |x - x0|_1 of a grain: the rounding of near_at (near_eps)
    const std::uint64_t epoch = ++work.epoch;
#pragma omp parallel num_threads(nt) if (nt > 1) reduction(max : spread)
    {
      // Fewer threads than asked for (a thread limit): the first takes the missing ranges.
      const int tid = nt > 1 ? omp_get_thread_num() : 0, got = nt > 1 ? omp_get_num_threads() : 1;
      for (int k = tid; k < nt; k += got) {
        const double t0 = nt > 1 ? omp_get_wtime() : 0.0;
        const std::size_t b0 = work.cut[k], b1 = work.cut[k + 1];
        const std::size_t lo = work.blocks[b0];
        work.kept[k].clear();
        for (std::size_t b = b0; b < b1; ++b)
          block<Measure>(ctx, b, tid, lo, full, make_near ? x0 : nullptr, spread, work.kept[k],
                         partial, records);
        if (nt > 1) {
          work.seconds[k] = omp_get_wtime() - t0;
          work.blocks_done[k].store(epoch, std::memory_order_release);
        }
      }
      // Range k's forces are complete once the ranges above it have finished their blocks and
      // its reactions are gathered; its kick (and the next step's opening) follows at once. A
      // thread's own later ranges are done by now, so it never waits on itself.
      for (int k = tid; k < nt; k += got) {
        if (nt > 1) {
          for (int q = k + 1; q < nt; ++q)
            for (unsigned spins = 0; work.blocks_done[q].load(std::memory_order_acquire) != epoch;)
              if (++spins % 4096 == 0)
                std::this_thread::yield(); // more threads than CPUs: let the others run
              else
                cpu_relax();
          gather_reactions(ctx, k, work.first_grain(k), work.end_grain(k));
        }
        if (ctx.kick) {
          if (ctx.open_next)
            work.opened[k] = kick_and_open(ctx, work.first_grain(k), work.end_grain(k), x0,
                                           near_next ? &work : nullptr);
          else
            kick(ctx, work.first_grain(k), work.end_grain(k));
        }
      }
    }
    work.near_valid = near_next;
    if (full) {
      work.near_made += make_near;
      // A float holds x - x0 to 2^-24 relative in each component: 2^-23 of the 1-norm bounds
      // the error's length (the margin covers the subtraction's rounding).
      work.near_eps = 0x1p-23 * spread + 0x1p-149; // + the spacing of subnormal floats
    }
    if (nt > 1) work.rebalance();
    if constexpr (Measure) {
      for (auto& part : partial) {
        if (tally) {
          for (int w = 0; w < 3; ++w) tally->wall_force[w] += part.wall_force[w];
          tally->pair_contacts += part.pair_contacts;
          tally->wall_contacts += part.wall_contacts;
          tally->max_overlap = std::max(tally->max_overlap, part.max_overlap);
          tally->elastic_energy += part.elastic;
          tally->dissipated += part.dissipated;
        }
        if (records) records->insert(records->end(), part.records.begin(), part.records.end());
      }
    }
  }

  /// The second half kick of grains [i0, i1) (a local copy: the stores could alias the
  /// constants).
  static void kick(ForceLoopContext& ctx, std::size_t i0, std::size_t i1) noexcept {
    const HalfKick k = *ctx.kick;
    Particles& p = ctx.state.particles;
    for (std::size_t i = i0; i < i1; ++i) k.template apply<Tangential::kHasTorque, Uniform>(p, i);
  }
  /// The same, then the next step's first half kick and drift (`near`: the near list the next
  /// step will hold, whose bounds the drift gathers too).
  static DriftBounds kick_and_open(ForceLoopContext& ctx, std::size_t i0, std::size_t i1,
                                   const Vec3* x0, const ThreadWork* near) noexcept {
    const HalfKick k = *ctx.kick;
    const Drift d{ctx.dt, x0, near, x0 ? ctx.work.slab_of_grain() : nullptr};
    Particles& p = ctx.state.particles;
    DriftBounds b;
    for (std::size_t i = i0; i < i1; ++i) {
      d.apply(p, i, k.template apply<Tangential::kHasTorque, Uniform, 2>(p, i), b);
    }
    return b;
  }

  /// One block of grains, in passes: find the touching list entries and walls (no branch on the
  /// outcome: a mispredicted branch per entry cost more than the contact law); load them into
  /// lanes; evaluate the law over all lanes at once; add each grain's own terms; then the
  /// reactions onto the partners: added at once from `lo` (the start of this thread's range)
  /// up, kept in `kept` below it.
  template <bool Measure>
  void block(ForceLoopContext& ctx, std::size_t b, int tid, std::size_t lo, bool full,
             const Vec3* near_x0, double& spread, std::vector<ThreadWork::Reaction>& kept,
             std::vector<Partial>& partial, const std::vector<ContactRecord>* records) {
    Particles& p = ctx.state.particles;
    NeighbourList& nl = ctx.state.list;
    ThreadWork& work = ctx.work;
    const double L = ctx.box.length, W = ctx.box.width;
    const std::size_t i0 = work.blocks[b], i1 = work.blocks[b + 1];
    Vec3* const F = p.f.data();
    Vec3* const T = p.t.data();
    [[maybe_unused]] Partial* part = Measure ? &partial[b] : nullptr;
    std::vector<ContactRecord>* const rec = Measure && records ? &part->records : nullptr;
    ContactBatch& pb = work.pairs[tid];
    ContactBatch& wb = work.walls[tid];
    const std::size_t n = full ? find_pairs<true>(p, nl, work, pb, b, near_x0, spread, L, W)
                               : find_pairs<false>(p, nl, work, pb, b, nullptr, spread, L, W);
    load_pairs(p, nl, pb, n);
    const std::size_t m = find_walls(p, ctx.state.walls, wb, work.wall_touching.data(), work, b, W);
    evaluate_pairs<Measure>(pb, n, ctx.dt);
    evaluate_walls<Measure>(wb, m, ctx.dt);
    const Vec3 g = ctx.gravity, mg = m_ * g; // locals: F's stores could alias them
    for (std::size_t i = i0; i < i1; ++i) {
      F[i] = Uniform ? mg : p.m[i] * g;
      T[i] = Vec3{};
    }
    for (std::size_t k = 0; k < m; ++k)
      scatter_wall<Measure>(p, ctx.state.walls, wb, k, F, T, part, rec);
    scatter_pairs<Measure>(p, nl, pb, n, lo, F, T, kept, part, rec, L, W);
  }

  using C = ContactBatch;

  /// The image of j that entry `en` interacts through. One function for the filter, the lanes
  /// and the contact records: the lanes' geometry must have the filter's bits. Between side
  /// walls y is not periodic and sy is 0: adding 0 W would change no bit of the distance.
  /// The shifts come from a table, one load instead of a conversion and a product per entry:
  /// -L, 0 and L are exactly (-1) L, 0 L and 1 L, so the bits are the same.
  struct Shifts {
    double x[3], y[3];
    Shifts(double L, double W) noexcept : x{-L, 0.0, L}, y{-W, 0.0, W} {}
  };
  static Vec3 image(const Vec3& xj, int sx, int sy, const Shifts& s) noexcept {
    if constexpr (SideWalls) return {xj.x + s.x[sx + 1], xj.y, xj.z};
    return {xj.x + s.x[sx + 1], xj.y + s.y[sy + 1], xj.z};
  }
  static Vec3 image(const Vec3& xj, const PairEntry& en, const Shifts& s) noexcept {
    return image(xj, en.sx, en.sy, s);
  }

  static constexpr int kWalls = SideWalls ? 3 : 1;

  /// The walls' lists (ThreadWork::wall_at): for the list's rebuild positions, or with `now`
  /// (or no rebuild positions) for the present ones; then cut by block.
  void make_wall_lists(ForceLoopContext& ctx, bool now) const {
    ThreadWork& work = ctx.work;
    const Particles& p = ctx.state.particles;
    const std::vector<Vec3>& x0 = ctx.state.list.x_at_rebuild;
    const bool at_rebuild = !now && x0.size() == p.size();
    const double reach = 0.5 * ctx.state.list.skin * (1.0 + 1e-9);
    ctx.state.walls.remake(p, at_rebuild ? x0 : p.x, ctx.box.width, kWalls, reach,
                           Tangential::kHasHistory);
    for (int w = 0; w < 3; ++w) {
      const std::vector<std::uint32_t>& g = ctx.state.walls.grain[w];
      std::vector<std::uint32_t>& at = work.wall_at[w];
      at.resize(work.blocks.size());
      for (std::size_t b = 0; b < work.blocks.size(); ++b)
        at[b] = std::uint32_t(std::lower_bound(g.begin(), g.end(), work.blocks[b]) - g.begin());
    }
    work.walls_screened = at_rebuild;
  }

  /// Pass 1: the touching list entries of block b become lanes (their entry and grain; every
  /// entry scanned is written, the count advances only for touching ones); the entries whose
  /// contact just ended get their spring reset. Returns the number of lanes.
  /// `Full`: every entry of the block's grains is scanned, and with `near_x0` (the rebuild
  /// positions) the block's near list is made on the way (ThreadWork::near; `spread` gathers
  /// the largest |x - x0|_1); else only the near list's entries: the same lanes, since no
  /// other entry can be touching.
  template <bool Full>
  CHUTE_PASS std::size_t find_pairs(const Particles& p, NeighbourList& nl, ThreadWork& work,
                                    ContactBatch& b, std::size_t blk, const Vec3* near_x0,
                                    double& spread, double L, double W) const noexcept {
    // Raw pointers in registers: the flag stores (bytes) could alias any vector's bookkeeping,
    // which the compiler would otherwise reload on every entry.
    ContactBatch::Lane* const lane = b.lane.data();
    double *const dx = b.col(C::kDx), *const dy = b.col(C::kDy), *const dz = b.col(C::kDz);
    const Vec3* const X = p.x.data();
    const double* const R = p.r.data();
    const PairEntry* const E = nl.entries.data();
    const std::uint32_t* const off = nl.offsets.data();
    std::uint8_t* const was = work.entry_touching.data();
    const std::size_t i0 = work.blocks[blk], i1 = work.blocks[blk + 1];
    const std::uint32_t e0 = work.block_entry[blk];
    std::uint64_t* const near = work.near.data() + (work.near.empty() ? 0 : e0);
    // Locals, not members: the flag stores could alias *this, and the compiler would reload.
    const Shifts shifts(L, W);
    [[maybe_unused]] const double r = r_, rs2 = rs_ * rs_;
    const double ns = work.near_skin, near2 = (rs_ + ns) * (rs_ + ns);
    [[maybe_unused]] Vec3* const H = nl.history.data();
    std::size_t n = 0, m = 0;
    // One entry: its lane, and with Full whether it goes into the near list.
    const auto visit = [&](std::uint32_t e, std::size_t i, const Vec3& xi, double ri,
                           std::uint32_t j, int sx, int sy) {
      const Vec3 d = xi - image(X[j], sx, sy, shifts);
      [[maybe_unused]] const double rs = Uniform ? 0.0 : ri + R[j];
      const double d2 = norm2(d);
      const bool touching = !(d2 >= (Uniform ? rs2 : rs * rs)); // NaN counts: tripwire
      // The lane's geometry is kept (pass 1b would compute the same bits again).
      lane[n] = {e, std::uint32_t(i), j};
      dx[n] = d.x, dy[n] = d.y, dz[n] = d.z;
      n += touching;
      // Pass 1b loads the springs by entry, a stream with gaps the hardware prefetcher does
      // not follow: asked for here, they arrive while the block's other entries are scanned.
      if constexpr (Tangential::kHasHistory) __builtin_prefetch(H + e, 1, 3);
      if constexpr (Full) {
        if (near_x0) {
          near[m] = ThreadWork::NearEntry::pack(e - e0, std::uint32_t(i - i0), j, sx, sy);
          m += !(d2 >= (Uniform ? near2 : (rs + ns) * (rs + ns)));
        }
      }
      if constexpr (Tangential::kHasHistory) {
        // A contact that just ended: rare, so a branch the predictor gets right.
        if (was[e] > std::uint8_t(touching)) [[unlikely]]
          H[e] = Vec3{};
        was[e] = touching;
      }
    };
    if constexpr (Full) {
      double far = 0;
      for (std::size_t i = i0; i < i1; ++i) {
        const Vec3 xi = X[i];
        [[maybe_unused]] const double ri = Uniform ? r : R[i];
        const std::uint32_t e1 = off[i + 1];
        for (std::uint32_t e = off[i]; e < e1; ++e) {
          const PairEntry en = E[e];
          visit(e, i, xi, ri, en.j, en.sx, en.sy);
        }
        if (near_x0) {
          const Vec3 a = xi - near_x0[i];
          work.near_at[i] = {float(a.x), float(a.y), float(a.z)};
          far = std::max(far, std::abs(a.x) + std::abs(a.y) + std::abs(a.z));
        }
      }
      if (near_x0) work.near_count[blk] = std::uint32_t(m);
      spread = std::max(spread, far);
    } else {
      for (std::uint32_t k = 0, k1 = work.near_count[blk]; k < k1; ++k) {
        const ThreadWork::NearEntry q = ThreadWork::NearEntry::unpack(near[k]);
        const std::size_t i = i0 + q.grain;
        visit(e0 + q.entry, i, X[i], Uniform ? r : R[i], q.j, q.sx, q.sy);
      }
    }
    return n;
  }

  /// Pass 1b: the bodies' data of the n touching lanes (their geometry is pass 1's).
  CHUTE_PASS void load_pairs(const Particles& p, const NeighbourList& nl, ContactBatch& b,
                             std::size_t n) const noexcept {
    const ContactBatch::Lane* const lane = b.lane.data();
    double *const ri = b.col(C::kRi), *const rj = b.col(C::kRj);
    double *const mi = b.col(C::kMi), *const mj = b.col(C::kMj);
    double *const vx = b.col(C::kVx), *const vy = b.col(C::kVy), *const vz = b.col(C::kVz);
    double *const ax = b.col(C::kAx), *const ay = b.col(C::kAy), *const az = b.col(C::kAz);
    double *const hx = b.col(C::kHx), *const hy = b.col(C::kHy), *const hz = b.col(C::kHz);
    const Vec3 *const V = p.v.data(), *const Om = p.w.data();
    const double *const R = p.r.data(), *const M = p.m.data();
    const Vec3* const H = nl.history.data();
    [[maybe_unused]] const double r = r_; // a local: the column stores could alias *this
    for (std::size_t k = 0; k < n; ++k) {
      const std::size_t i = lane[k].i, j = lane[k].j;
      if constexpr (!Uniform) ri[k] = R[i], rj[k] = R[j], mi[k] = M[i], mj[k] = M[j];
      const Vec3 v = V[i] - V[j];
      vx[k] = v.x, vy[k] = v.y, vz[k] = v.z;
      if constexpr (Tangential::kHasTorque) {
        const Vec3 a = (Uniform ? r : R[i]) * Om[i] + (Uniform ? r : R[j]) * Om[j];
        ax[k] = a.x, ay[k] = a.y, az[k] = a.z;
      }
      if constexpr (Tangential::kHasHistory) {
        const Vec3 h = H[lane[k].entry];
        hx[k] = h.x, hy[k] = h.y, hz[k] = h.z;
      }
    }
  }

  /// Walls of block blk's grains as lanes, wall by wall (base, y = 0, y = W), so each grain
  /// still meets its walls in that order; the wall's normal, pointing into the grain, goes in
  /// the d columns and the overlap in kOverlap. A wall is a body of infinite radius and mass at
  /// rest: the same law with its own constants. The grains tested are the block's slots of each
  /// wall's list (ThreadWork::wall_at); a lane's j is its slot, where its spring is.
  CHUTE_PASS std::size_t find_walls(const Particles& p, WallList& walls, ContactBatch& b,
                                    std::uint8_t* was, const ThreadWork& work, std::size_t blk,
                                    double W) const noexcept {
    ContactBatch::Lane* const lane = b.lane.data();
    double* const delta = b.col(C::kOverlap);
    double *const nx = b.col(C::kDx), *const ny = b.col(C::kDy), *const nz = b.col(C::kDz);
    const Vec3 *const X = p.x.data(), *const V = p.v.data(), *const Om = p.w.data();
    const double *const R = p.r.data(), *const M = p.m.data();
    const double r = r_; // a local: the lane stores could alias *this
    const auto overlap = [&](int w, std::size_t i) {
      return wall_overlap(w, X[i], Uniform ? r : R[i], W);
    };
    std::size_t m = 0;
    for (int w = 0; w < kWalls; ++w) {
      [[maybe_unused]] Vec3* const h = walls.spring[w].data();
      [[maybe_unused]] const std::uint8_t bit = std::uint8_t(1u << w);
      const std::uint32_t* const g = walls.grain[w].data();
      for (std::uint32_t k = work.wall_at[w][blk], k1 = work.wall_at[w][blk + 1]; k < k1; ++k) {
        const std::uint32_t i = g[k];
        const bool touching = !(overlap(w, i) <= 0.0); // NaN counts, as for pairs
        lane[m] = {std::uint32_t(w), i, k};
        m += touching;
        if constexpr (Tangential::kHasHistory) {
          if ((was[i] & bit) && !touching) h[k] = Vec3{}; // a contact that ended: rare
          was[i] = std::uint8_t((was[i] & ~bit) | (touching ? bit : 0u));
        }
      }
    }
    double *const ri = b.col(C::kRi), *const mi = b.col(C::kMi);
    double *const vx = b.col(C::kVx), *const vy = b.col(C::kVy), *const vz = b.col(C::kVz);
    double *const ax = b.col(C::kAx), *const ay = b.col(C::kAy), *const az = b.col(C::kAz);
    double *const hx = b.col(C::kHx), *const hy = b.col(C::kHy), *const hz = b.col(C::kHz);
    for (std::size_t k = 0; k < m; ++k) {
      const std::size_t i = lane[k].i;
      const int w = int(lane[k].entry);
      delta[k] = overlap(w, i);
      nx[k] = 0.0, ny[k] = w == kWallLow ? 1.0 : w == kWallHigh ? -1.0 : 0.0;
      nz[k] = w == kBase ? 1.0 : 0.0;
      if constexpr (!Uniform) ri[k] = R[i], mi[k] = M[i];
      vx[k] = V[i].x, vy[k] = V[i].y, vz[k] = V[i].z;
      if constexpr (Tangential::kHasTorque) {
        const Vec3 a = (Uniform ? r : R[i]) * Om[i];
        ax[k] = a.x, ay[k] = a.y, az[k] = a.z;
      }
      if constexpr (Tangential::kHasHistory) {
        const Vec3 h = walls.spring[w][lane[k].j];
        hx[k] = h.x, hy[k] = h.y, hz[k] = h.z;
      }
    }
    return m;
  }

  /// Pass 2: the pair law on every lane. One loop without branches (the sub-models use
  /// selects), which the compiler turns into vector instructions: the square roots and
  /// divisions of several contacts overlap instead of waiting on each other. `ivdep`: the
  /// columns are disjoint.
  template <bool Measure>
  CHUTE_LAW_PASS void evaluate_pairs(ContactBatch& b, std::size_t n, double dt) const noexcept {
    const double *const dx = b.col(C::kDx), *const dy = b.col(C::kDy), *const dz = b.col(C::kDz);
    const double *const ri = b.col(C::kRi), *const rj = b.col(C::kRj);
    const double *const mi = b.col(C::kMi), *const mj = b.col(C::kMj);
    // Locals: the lanes' stores could alias the members, which would then be read per lane.
    const ContactLaw<Tangential> law = pair_;
    [[maybe_unused]] const double r = r_, rs = rs_, m_pair = m_pair_;
#pragma GCC ivdep
    for (std::size_t k = 0; k < n; ++k) {
      const Vec3 d{dx[k], dy[k], dz[k]};
      const double dist = std::sqrt(norm2(d));
      const Vec3 nrm = (1.0 / dist) * d;
      const double delta = (Uniform ? rs : ri[k] + rj[k]) - dist;
      const double m_eff = Uniform ? m_pair : mi[k] * mj[k] / (mi[k] + mj[k]);
      lane<Measure, !Uniform>(law, b, k, nrm, delta, m_eff, Uniform ? r : ri[k],
                              Uniform ? r : rj[k], dt);
    }
  }

  /// Pass 2 for the wall lanes: the reduced mass is the grain's own.
  template <bool Measure>
  CHUTE_LAW_PASS void evaluate_walls(ContactBatch& b, std::size_t m, double dt) const noexcept {
    const double *const nx = b.col(C::kDx), *const ny = b.col(C::kDy), *const nz = b.col(C::kDz);
    const double *const delta = b.col(C::kOverlap), *const mi = b.col(C::kMi);
    const double* const ri = b.col(C::kRi);
    const ContactLaw<Tangential> law = wall_;
    [[maybe_unused]] const double r = r_, m1 = m_;
#pragma GCC ivdep
    for (std::size_t k = 0; k < m; ++k)
      lane<Measure, false>(law, b, k, Vec3{nx[k], ny[k], nz[k]}, delta[k], Uniform ? m1 : mi[k],
                           Uniform ? r : ri[k], 0.0, dt);
  }

  /// One lane of pass 2: relative velocity at the contact point, the law, and what pass 3 adds.
  /// `TorqueJ`: j's torque differs from i's (pairs of two sizes); else pass 3 gives j i's (equal
  /// radii) or nothing (a wall).
  template <bool Measure, bool TorqueJ>
  CHUTE_INLINE static void lane(const ContactLaw<Tangential>& law, ContactBatch& b, std::size_t k,
                                const Vec3& nrm, double delta, double m_eff, double r_i,
                                [[maybe_unused]] double r_j, double dt) noexcept {
    Vec3 v_rel{b.col(C::kVx)[k], b.col(C::kVy)[k], b.col(C::kVz)[k]};
    // The spin term is tangential: a variant without torques (spins never change) skips it.
    if constexpr (Tangential::kHasTorque)
      v_rel = v_rel - cross(Vec3{b.col(C::kAx)[k], b.col(C::kAy)[k], b.col(C::kAz)[k]}, nrm);
    Vec3 xi{};
    if constexpr (Tangential::kHasHistory)
      xi = Vec3{b.col(C::kHx)[k], b.col(C::kHy)[k], b.col(C::kHz)[k]};
    double lane_diss = 0.0;
    const ContactForce cf =
        law.evaluate(nrm, delta, v_rel, m_eff, dt, &xi, Measure ? &lane_diss : nullptr);
    b.col(C::kFx)[k] = cf.total.x, b.col(C::kFy)[k] = cf.total.y, b.col(C::kFz)[k] = cf.total.z;
    if constexpr (Tangential::kHasHistory)
      b.col(C::kHx)[k] = xi.x, b.col(C::kHy)[k] = xi.y, b.col(C::kHz)[k] = xi.z;
    if constexpr (Tangential::kHasTorque) {
      const Vec3 tq = cross(nrm, cf.tangential);
      const Vec3 t_i = r_i * tq;
      b.col(C::kTix)[k] = t_i.x, b.col(C::kTiy)[k] = t_i.y, b.col(C::kTiz)[k] = t_i.z;
      if constexpr (TorqueJ) {
        const Vec3 t_j = r_j * tq;
        b.col(C::kTjx)[k] = t_j.x, b.col(C::kTjy)[k] = t_j.y, b.col(C::kTjz)[k] = t_j.z;
      }
    }
    if constexpr (Measure) {
      b.col(C::kDelta)[k] = delta;
      b.col(C::kElasticN)[k] = law.normal.elastic_energy(delta);
      b.col(C::kElasticT)[k] = law.tangential.elastic_energy(xi);
      b.col(C::kDiss)[k] = lane_diss;
    }
  }

  static Vec3 get3(ContactBatch& b, C::Col c, std::size_t k) noexcept {
    return {b.col(c)[k], b.col(C::Col(c + 1))[k], b.col(C::Col(c + 2))[k]};
  }

  /// What a measured step sums over the lanes, pairs and walls alike, in lane order.
  static void add_measured(Partial* part, ContactBatch& b, std::size_t k) noexcept {
    part->max_overlap = std::max(part->max_overlap, b.col(C::kDelta)[k]);
    part->elastic += b.col(C::kElasticN)[k];
    if constexpr (Tangential::kHasHistory) part->elastic += b.col(C::kElasticT)[k];
    part->dissipated += b.col(C::kDiss)[k];
  }

  /// Pass 3 for the pair lanes, in lane order: the force and torque onto i, the spring into the
  /// list, and the reaction onto j: added at once from `lo` (the start of this thread's range)
  /// up, kept below it. In lane order each grain has its own terms before any reaction reaches
  /// it (reactions come from higher grains), and receives them in list order: the fixed order.
  template <bool Measure>
  CHUTE_PASS void scatter_pairs(const Particles& p, NeighbourList& nl, ContactBatch& b,
                                std::size_t n, std::size_t lo, Vec3* F, Vec3* T,
                                std::vector<ThreadWork::Reaction>& kept, Partial* part,
                                std::vector<ContactRecord>* records, double L, double W) {
    const ContactBatch::Lane* const lane = b.lane.data();
    Vec3* const H = nl.history.data();
    const double *const fx = b.col(C::kFx), *const fy = b.col(C::kFy), *const fz = b.col(C::kFz);
    const double *const tix = b.col(C::kTix), *const tiy = b.col(C::kTiy),
                        *const tiz = b.col(C::kTiz);
    // Equal radii: j's torque is i's (lane()).
    const double *const tjx = b.col(Uniform ? C::kTix : C::kTjx),
                        *const tjy = b.col(Uniform ? C::kTiy : C::kTjy),
                        *const tjz = b.col(Uniform ? C::kTiz : C::kTjz);
    const double *const hx = b.col(C::kHx), *const hy = b.col(C::kHy), *const hz = b.col(C::kHz);
    for (std::size_t k = 0; k < n; ++k) {
      const std::uint32_t e = lane[k].entry, j = lane[k].j;
      const std::size_t i = lane[k].i;
      const Vec3 f{fx[k], fy[k], fz[k]};
      F[i] += f;
      if constexpr (Tangential::kHasTorque) T[i] -= Vec3{tix[k], tiy[k], tiz[k]};
      if constexpr (Tangential::kHasHistory) H[e] = Vec3{hx[k], hy[k], hz[k]};
      [[maybe_unused]] const Vec3 tj{tjx[k], tjy[k], tjz[k]};
      if (j >= lo) {
        F[j] -= f;
        if constexpr (Tangential::kHasTorque) T[j] -= tj;
      } else {
        kept.push_back({j, f, tj});
      }
      if constexpr (Measure) {
        ++part->pair_contacts;
        add_measured(part, b, k);
        if (records)
          records->push_back({std::uint32_t(i), std::int32_t(j), p.x[i],
                              image(p.x[j], nl.entries[e], Shifts(L, W)), f});
      }
    }
  }

  /// After the barrier, thread k: grains [lo, hi) take the reactions kept for them by the
  /// threads above, which in the fixed order come after all others: thread k + 1's first (its
  /// entries are the lower), each list in the order it was made.
  CHUTE_PASS static void gather_reactions(ForceLoopContext& ctx, int k, std::size_t lo,
                                          std::size_t hi) noexcept {
    Vec3* const F = ctx.state.particles.f.data();
    Vec3* const T = ctx.state.particles.t.data();
    for (int src = k + 1; src < ctx.work.threads; ++src)
      for (const ThreadWork::Reaction& r : ctx.work.kept[src]) {
        if (r.j < lo || r.j >= hi) continue;
        F[r.j] -= r.f;
        if constexpr (Tangential::kHasTorque) T[r.j] -= r.t;
      }
  }

  /// Pass 3, one wall lane.
  template <bool Measure>
  static void scatter_wall(const Particles& p, WallList& walls, ContactBatch& b, std::size_t k,
                           Vec3* F, Vec3* T, Partial* part,
                           std::vector<ContactRecord>* records) noexcept {
    const std::uint32_t w = b.lane[k].entry;
    const std::size_t i = b.lane[k].i;
    const Vec3 f = get3(b, C::kFx, k);
    F[i] += f;
    if constexpr (Tangential::kHasTorque) T[i] -= get3(b, C::kTix, k);
    if constexpr (Tangential::kHasHistory) walls.spring[w][b.lane[k].j] = get3(b, C::kHx, k);
    if constexpr (Measure) {
      part->wall_force[w] -= f;
      ++part->wall_contacts;
      add_measured(part, b, k);
      const double delta = b.col(C::kDelta)[k];
      if (records)
        records->push_back({std::uint32_t(i), -1 - std::int32_t(w), p.x[i],
                            p.x[i] - (p.r[i] - delta) * get3(b, C::kDx, k), f});
    }
  }

  ContactLaw<Tangential> pair_, wall_;
  UniformGrain grain_;
  double r_, m_, rs_, m_pair_; ///< the uniform grain's r, m, r + r, m m / (m + m)
  std::string name_;
};

} // namespace chute::dem
