#pragma once
// The force loop, compiled once per combination of effects. A variant without tangential
// history stores none and computes no torques; a variant without side walls has no wall code.
// Selection happens once at setup (force_loop_registry.cpp); nothing checks flags per contact.
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "chute/dem/contact/contact_law.hpp"
#include "chute/dem/simulation.hpp"

namespace chute::dem {

/// One thread's lane buffers: the touching contacts of a block of grains as a structure of
/// arrays, so the contact law runs over them in one loop the compiler vectorises (the law is
/// branch-free). Columns of `capacity` lanes each, `stride` apart, in one allocation.
struct ContactBatch {
  // clang-format off
  enum Col : std::size_t {
    kDx, kDy, kDz, kOverlap, kRi, kRj, kMi, kMj, // d_ij (a wall's normal), a wall's overlap, bodies
    kVx, kVy, kVz, kAx, kAy, kAz,                // v_i - v_j and R_i w_i + R_j w_j
    kHx, kHy, kHz,                               // tangential history, in and out
    kFx, kFy, kFz, kTix, kTiy, kTiz, kTjx, kTjy, kTjz, // force on i, torques on i and j
    kDelta, kElasticN, kElasticT, kDiss,         // for measured steps only
    kColumns
  };
  // clang-format on
  std::size_t capacity = 0, stride = 0;
  std::vector<double> data;
  std::vector<std::uint32_t> entry, gi, gj; ///< list entry (or wall), grains i and j of a lane
  std::vector<std::uint32_t> apart;         ///< list entries whose contact just ended

  void reserve(std::size_t cap) {
    if (cap <= capacity) return;
    capacity = cap;
    // Columns a power of two apart would share cache sets (30 of them are live in the kernel
    // loop): skew each by one cache line.
    stride = (cap + 7) / 8 * 8 + 8;
    data.assign(kColumns * stride, 0.0);
    entry.assign(cap, 0);
    gi.assign(cap, 0);
    gj.assign(cap, 0);
    apart.assign(cap, 0);
  }
  double* col(Col c) noexcept { return data.data() + c * stride; }
};

/// How the grains are shared among threads: contiguous index ranges of about equal estimated
/// cost (list entries, touching pairs and walls), cut again after every list rebuild. Each pair is
/// listed once, with j > i, so a thread writes the forces of its own range directly and those of
/// partners beyond its range into its own buffer; after a barrier every thread adds the earlier
/// threads' buffers into its range, in thread order, and zeroes them again. Deterministic for a
/// thread count; nothing of it is used with one thread, where the loop writes the forces directly.
struct ThreadWork {
  int threads = 1;
  std::vector<std::size_t> begin;         ///< threads + 1 range bounds
  std::vector<std::size_t> reach;         ///< per thread: 1 + the largest partner index it lists
  std::vector<std::vector<Vec3>> f, t;    ///< per-thread buffers, zero between evaluations
  std::vector<std::uint64_t> cost;        ///< estimated cost per grain (threads > 1)
  std::vector<ContactBatch> pairs, walls; ///< lane buffers, per thread
  /// Which list entries, and which walls of each grain (bit w), were touching when the forces
  /// of this state were last evaluated: a history is non-zero only there, so only contacts
  /// that just ended need their spring reset (a few stores, not one per entry apart).
  /// prepare() marks everything as touching, so the first evaluation after a rebuild or a
  /// loaded state resets every spring that is apart.
  std::vector<std::uint8_t> entry_touching, wall_touching;
  /// A block of grains holds at most this many list entries and grains: enough lanes to keep
  /// the vector units busy, few enough that the lane buffers stay in the L1/L2 cache.
  static constexpr std::size_t kBlockEntries = 256, kBlockGrains = 128;
  /// Estimated costs, in list entries, of a touching pair or wall and of a grain (prepare()).
  static constexpr std::uint64_t kContactCost = 8, kGrainCost = 1;

  /// Cuts the ranges for the list as it is now (call after every rebuild or state load). The
  /// weights come from the positions at the rebuild, which a checkpoint holds, so a resumed run
  /// cuts the same ranges as an uninterrupted one.
  void prepare(const NeighbourList& nl, const Particles& p, const Periodicity& box, int nt) {
    const std::size_t n = p.size();
    threads = std::max(1, nt);
    begin.assign(threads + 1, n);
    begin[0] = 0;
    reach.assign(threads, 0);
    cost.clear();
    std::size_t widest = 0; // a block holds at least one grain, whatever its entry count
    for (std::size_t i = 0; i < n; ++i)
      widest = std::max<std::size_t>(widest, nl.offsets[i + 1] - nl.offsets[i]);
    entry_touching.assign(nl.entries.size(), 1);
    wall_touching.assign(n, 7);
    pairs.resize(threads);
    walls.resize(threads);
    for (auto& b : pairs) b.reserve(std::max(kBlockEntries, widest));
    for (auto& b : walls) b.reserve(3 * kBlockGrains);
    if (threads == 1 || n == 0) {
      f.clear();
      t.clear();
      return;
    }
    // Cost in units of a list entry that is not touching (measured on the chute bed with perf,
    // one thread: ~3.3 ns to test an entry, ~26 ns more to load, evaluate and add a touching
    // pair or wall, ~4 ns for the wall tests of a grain): a contact costs ~8 entries, a grain
    // ~1 (kContactCost, kGrainCost). Touching is judged at the rebuild positions.
    const std::vector<Vec3>& x = nl.x_at_rebuild;
    const bool positions = x.size() == n; // always, once the list has been built
    const bool walls = !box.periodic_y;
    cost.assign(n, 0);
    std::uint64_t total = 0;
    for (std::size_t i = 0; i < n; ++i) {
      std::uint64_t c = kGrainCost + (nl.offsets[i + 1] - nl.offsets[i]);
      for (std::uint32_t e = nl.offsets[i]; positions && e < nl.offsets[i + 1]; ++e) {
        const PairEntry& en = nl.entries[e];
        const Vec3 d{x[i].x - x[en.j].x - en.sx * box.length,
                     x[i].y - x[en.j].y - en.sy * box.width, x[i].z - x[en.j].z};
        const double rs = p.r[i] + p.r[en.j];
        c += kContactCost * (norm2(d) < rs * rs);
      }
      if (positions)
        c += kContactCost *
             ((x[i].z < p.r[i]) + (walls && (x[i].y < p.r[i] || box.width - x[i].y < p.r[i])));
      cost[i] = c;
      total += c;
    }
    std::uint64_t done = 0;
    int k = 1;
    for (std::size_t i = 0; i < n && k < threads; ++i) {
      done += cost[i];
      while (k < threads && done * std::uint64_t(threads) >= total * std::uint64_t(k))
        begin[k++] = i + 1;
    }
    for (int k2 = 0; k2 < threads; ++k2)
      for (std::size_t i = begin[k2]; i < begin[k2 + 1]; ++i)
        for (std::uint32_t e = nl.offsets[i]; e < nl.offsets[i + 1]; ++e)
          reach[k2] = std::max<std::size_t>(reach[k2], nl.entries[e].j + 1);
    if (f.size() != std::size_t(threads) || f[0].size() != n) {
      f.assign(threads, std::vector<Vec3>(n));
      t.assign(threads, std::vector<Vec3>(n));
    }
  }
};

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

struct ForceLoopContext {
  EngineState& state;
  const Periodicity& box;
  const Vec3& gravity;
  double dt;
  ThreadWork& work; // prepared for the current list
};

class ForceLoop {
public:
  virtual ~ForceLoop() = default;
  virtual void compute(ForceLoopContext& ctx, StepTally* tally,
                       std::vector<ContactRecord>* records) = 0;
  virtual const char* name() const noexcept = 0;
  virtual bool has_history() const noexcept = 0;
  virtual bool has_torque() const noexcept = 0;
};

template <class Tangential, bool SideWalls>
class ForceLoopImpl final : public ForceLoop {
public:
  ForceLoopImpl(const ContactLaw<Tangential>& pair, const ContactLaw<Tangential>& wall,
                const char* name)
      : pair_(pair), wall_(wall), name_(name) {}

  const char* name() const noexcept override { return name_; }
  bool has_history() const noexcept override { return Tangential::kHasHistory; }
  bool has_torque() const noexcept override { return Tangential::kHasTorque; }

  void compute(ForceLoopContext& ctx, StepTally* tally,
               std::vector<ContactRecord>* records) override {
    if (tally || records)
      run<true>(ctx, tally, records);
    else
      run<false>(ctx, nullptr, nullptr);
  }

private:
  template <bool Measure>
  void run(ForceLoopContext& ctx, StepTally* tally, std::vector<ContactRecord>* records) {
    Particles& p = ctx.state.particles;
    NeighbourList& nl = ctx.state.list;
    ThreadWork& work = ctx.work;
    const int nt = work.threads;
    // Per-thread partial sums, reduced in thread order: deterministic for a given thread count.
    std::vector<Partial> partial(Measure ? nt : 0);
    const double L = ctx.box.length, W = ctx.box.width;
    const double dt = ctx.dt;

#pragma omp parallel num_threads(nt) if (nt > 1)
    {
      const int tid = nt > 1 ? omp_get_thread_num() : 0;
      const std::size_t lo = work.begin[tid], hi = work.begin[tid + 1];
      Vec3* const F = p.f.data();
      Vec3* const T = p.t.data();
      // Partners beyond this thread's range go to its buffer (with one thread there are none).
      Vec3* const BF = nt > 1 ? work.f[tid].data() : F;
      Vec3* const BT = nt > 1 ? work.t[tid].data() : T;
      [[maybe_unused]] Partial* part = Measure ? &partial[tid] : nullptr;
      for (std::size_t i = lo; i < hi; ++i) {
        F[i] = p.m[i] * ctx.gravity;
        T[i] = Vec3{};
      }

      // Blocks of grains, each in four passes: find the touching list entries and walls (no
      // branch on the outcome: a mispredicted branch per entry cost more than the contact law);
      // load them into lanes; evaluate the law over all lanes at once; add the forces in list
      // order, then the walls. A grain's force receives its partners' terms
      // (from grains before it), then its own pairs', then its walls', exactly the order of a
      // contact-by-contact loop; the law's arithmetic is the same per lane; so the result is
      // that loop's, bit for bit.
      ContactBatch& pb = work.pairs[tid];
      ContactBatch& wb = work.walls[tid];
      for (std::size_t i0 = lo; i0 < hi;) {
        std::size_t i1 = i0 + 1;
        while (i1 < hi && i1 - i0 < ThreadWork::kBlockGrains &&
               nl.offsets[i1 + 1] - nl.offsets[i0] <= pb.capacity)
          ++i1;
        unsigned near = 0; // walls some grain of the block touches or touched (bit w)
        const std::size_t n = find_pairs(p, nl, pb, work.entry_touching.data(),
                                         work.wall_touching.data(), near, i0, i1, L, W);
        load_pairs(p, nl, pb, n);
        const std::size_t m =
            find_walls(p, ctx.state.wall_history, wb, work.wall_touching.data(), near, i0, i1, W);
        evaluate_pairs<Measure>(pb, n, dt);
        evaluate_walls<Measure>(wb, m, dt);
        scatter_pairs<Measure>(p, nl, pb, n, hi, F, T, BF, BT, part, records, L, W);
        for (std::size_t k = 0; k < m; ++k)
          scatter_wall<Measure>(p, ctx.state.wall_history, wb, k, F, T, part, records);
        i0 = i1;
      }
      if (nt > 1) {
#pragma omp barrier
        for (int k = 0; k < tid; ++k) { // only earlier threads list partners in this range
          const std::size_t stop = std::min(hi, work.reach[k]);
          Vec3* const bf = work.f[k].data();
          Vec3* const bt = work.t[k].data();
          for (std::size_t i = lo; i < stop; ++i) {
            F[i] += bf[i];
            bf[i] = Vec3{};
            if constexpr (Tangential::kHasTorque) {
              T[i] += bt[i];
              bt[i] = Vec3{};
            }
          }
        }
      }
    }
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

  struct Partial {
    std::array<Vec3, 3> wall_force{};
    std::size_t pair_contacts = 0, wall_contacts = 0;
    double max_overlap = 0, elastic = 0, dissipated = 0;
    std::vector<ContactRecord> records;
  };
  using C = ContactBatch;

  /// The image of j that entry `en` interacts through. One function for the filter, the lanes
  /// and the contact records: the lanes' geometry must have the filter's bits.
  static Vec3 image(const Vec3& xj, const PairEntry& en, double L, double W) noexcept {
    return {xj.x + en.sx * L, xj.y + en.sy * W, xj.z};
  }

  /// How far grain (x, r) reaches into wall w (> 0: touching): r - z, r - y and r - (W - y),
  /// each exactly. One function for the screen in pass 1 and the wall lanes.
  CHUTE_INLINE static double wall_overlap(int w, const Vec3& x, double r, double W) noexcept {
    const double coord = w == kBase ? x.z : x.y;
    const double c0 = w == kWallHigh ? W : 0.0, c1 = w == kWallHigh ? -1.0 : 1.0;
    return r - (c0 + c1 * coord);
  }
  static constexpr int kWalls = SideWalls ? 3 : 1;

  /// Pass 1: the touching list entries of grains [i0, i1) become lanes (their entry and grain;
  /// every entry is written, the count advances only for touching ones); the entries whose
  /// contact just ended get their spring reset. Returns the number of lanes. Also screens the
  /// walls while the grains' positions are at hand: bit w of `near` is set if some grain of the
  /// block touches wall w or touched it at the last evaluation (its spring needs a reset), so
  /// the wall pass skips the walls of blocks far from them (most blocks, for every wall).
  CHUTE_PASS static std::size_t find_pairs(const Particles& p, NeighbourList& nl, ContactBatch& b,
                                           std::uint8_t* was, const std::uint8_t* wall_was,
                                           unsigned& near, std::size_t i0, std::size_t i1, double L,
                                           double W) noexcept {
    // Raw pointers in registers: the flag stores (bytes) could alias any vector's bookkeeping,
    // which the compiler would otherwise reload on every entry.
    std::uint32_t* const entry = b.entry.data();
    std::uint32_t *const gi = b.gi.data(), *const gj = b.gj.data();
    std::uint32_t* const apart = b.apart.data();
    double *const dx = b.col(C::kDx), *const dy = b.col(C::kDy), *const dz = b.col(C::kDz);
    const Vec3* const X = p.x.data();
    const double* const R = p.r.data();
    const PairEntry* const E = nl.entries.data();
    const std::uint32_t* const off = nl.offsets.data();
    std::size_t n = 0, na = 0;
    unsigned wall_bits = 0;
    for (std::size_t i = i0; i < i1; ++i) {
      const Vec3 xi = X[i];
      const double ri = R[i];
      for (int w = 0; w < kWalls; ++w) // the walls' own test (NaN counts as touching)
        wall_bits |= unsigned(!(wall_overlap(w, xi, ri, W) <= 0.0)) << w;
      if constexpr (Tangential::kHasHistory) wall_bits |= wall_was[i];
      const std::uint32_t e1 = off[i + 1];
      for (std::uint32_t e = off[i]; e < e1; ++e) {
        const PairEntry en = E[e];
        const std::uint32_t j = en.j;
        const Vec3 d = xi - image(X[j], en, L, W);
        const double rs = ri + R[j];
        const bool touching = !(norm2(d) >= rs * rs); // NaN counts: the tripwire sees it
        // The lane's geometry is kept (pass 1b would compute the same bits again).
        entry[n] = e, gi[n] = std::uint32_t(i), gj[n] = j;
        dx[n] = d.x, dy[n] = d.y, dz[n] = d.z;
        n += touching;
        if constexpr (Tangential::kHasHistory) {
          apart[na] = e;
          na += was[e] & !touching;
          was[e] = touching;
        }
      }
    }
    if constexpr (Tangential::kHasHistory) {
      Vec3* const H = nl.history.data();
      for (std::size_t k = 0; k < na; ++k) H[apart[k]] = Vec3{};
    }
    near = wall_bits;
    return n;
  }

  /// Pass 1b: the bodies' data of the n touching lanes (their geometry is pass 1's).
  CHUTE_PASS static void load_pairs(const Particles& p, const NeighbourList& nl, ContactBatch& b,
                                    std::size_t n) noexcept {
    const std::uint32_t *const entry = b.entry.data(), *const gi = b.gi.data(),
                               *const gj = b.gj.data();
    double *const ri = b.col(C::kRi), *const rj = b.col(C::kRj);
    double *const mi = b.col(C::kMi), *const mj = b.col(C::kMj);
    double *const vx = b.col(C::kVx), *const vy = b.col(C::kVy), *const vz = b.col(C::kVz);
    double *const ax = b.col(C::kAx), *const ay = b.col(C::kAy), *const az = b.col(C::kAz);
    double *const hx = b.col(C::kHx), *const hy = b.col(C::kHy), *const hz = b.col(C::kHz);
    const Vec3 *const V = p.v.data(), *const Om = p.w.data();
    const double *const R = p.r.data(), *const M = p.m.data();
    const Vec3* const H = nl.history.data();
    for (std::size_t k = 0; k < n; ++k) {
      const std::size_t i = gi[k], j = gj[k];
      ri[k] = R[i], rj[k] = R[j], mi[k] = M[i], mj[k] = M[j];
      const Vec3 v = V[i] - V[j];
      vx[k] = v.x, vy[k] = v.y, vz[k] = v.z;
      if constexpr (Tangential::kHasTorque) {
        const Vec3 a = R[i] * Om[i] + R[j] * Om[j];
        ax[k] = a.x, ay[k] = a.y, az[k] = a.z;
      }
      if constexpr (Tangential::kHasHistory) {
        const Vec3 h = H[entry[k]];
        hx[k] = h.x, hy[k] = h.y, hz[k] = h.z;
      }
    }
  }

  /// Walls of grains [i0, i1) as lanes, wall by wall (base, y = 0, y = W), so each grain still
  /// meets its walls in that order; the wall's normal, pointing into the grain, goes in the d
  /// columns and the overlap in kOverlap. A wall is a body of infinite radius and mass at rest:
  /// the same law with its own constants. Walls not in `near` (pass 1) have nothing to do.
  CHUTE_PASS static std::size_t find_walls(const Particles& p,
                                           std::array<std::vector<Vec3>, 3>& history,
                                           ContactBatch& b, std::uint8_t* was, unsigned near,
                                           std::size_t i0, std::size_t i1, double W) noexcept {
    std::uint32_t* const wall = b.entry.data();
    std::uint32_t* const gi = b.gi.data();
    double* const delta = b.col(C::kOverlap);
    double *const nx = b.col(C::kDx), *const ny = b.col(C::kDy), *const nz = b.col(C::kDz);
    const Vec3 *const X = p.x.data(), *const V = p.v.data(), *const Om = p.w.data();
    const double *const R = p.r.data(), *const M = p.m.data();
    const auto overlap = [&](int w, std::size_t i) { return wall_overlap(w, X[i], R[i], W); };
    std::size_t m = 0;
    for (int w = 0; w < kWalls; ++w) {
      if (!(near >> w & 1u)) continue;
      [[maybe_unused]] Vec3* const h = history[w].data();
      [[maybe_unused]] const std::uint8_t bit = std::uint8_t(1u << w);
      for (std::size_t i = i0; i < i1; ++i) {
        const bool touching = !(overlap(w, i) <= 0.0); // NaN counts, as for pairs
        wall[m] = std::uint32_t(w), gi[m] = std::uint32_t(i);
        m += touching;
        if constexpr (Tangential::kHasHistory) {
          if ((was[i] & bit) && !touching) h[i] = Vec3{}; // a contact that ended: rare
          was[i] = std::uint8_t((was[i] & ~bit) | (touching ? bit : 0u));
        }
      }
    }
    double *const ri = b.col(C::kRi), *const mi = b.col(C::kMi);
    double *const vx = b.col(C::kVx), *const vy = b.col(C::kVy), *const vz = b.col(C::kVz);
    double *const ax = b.col(C::kAx), *const ay = b.col(C::kAy), *const az = b.col(C::kAz);
    double *const hx = b.col(C::kHx), *const hy = b.col(C::kHy), *const hz = b.col(C::kHz);
    for (std::size_t k = 0; k < m; ++k) {
      const std::size_t i = gi[k];
      const int w = int(wall[k]);
      delta[k] = overlap(w, i);
      nx[k] = 0.0, ny[k] = w == kWallLow ? 1.0 : w == kWallHigh ? -1.0 : 0.0;
      nz[k] = w == kBase ? 1.0 : 0.0;
      ri[k] = R[i], mi[k] = M[i];
      vx[k] = V[i].x, vy[k] = V[i].y, vz[k] = V[i].z;
      if constexpr (Tangential::kHasTorque) {
        const Vec3 a = R[i] * Om[i];
        ax[k] = a.x, ay[k] = a.y, az[k] = a.z;
      }
      if constexpr (Tangential::kHasHistory) {
        const Vec3 h = history[w][i];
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
#pragma GCC ivdep
    for (std::size_t k = 0; k < n; ++k) {
      const Vec3 d{dx[k], dy[k], dz[k]};
      const double dist = std::sqrt(norm2(d));
      const Vec3 nrm = (1.0 / dist) * d;
      const double delta = (ri[k] + rj[k]) - dist;
      lane<Measure>(pair_, b, k, nrm, delta, mi[k] * mj[k] / (mi[k] + mj[k]), dt);
    }
  }

  /// Pass 2 for the wall lanes: the reduced mass is the grain's own.
  template <bool Measure>
  CHUTE_LAW_PASS void evaluate_walls(ContactBatch& b, std::size_t m, double dt) const noexcept {
    const double *const nx = b.col(C::kDx), *const ny = b.col(C::kDy), *const nz = b.col(C::kDz);
    const double *const delta = b.col(C::kOverlap), *const mi = b.col(C::kMi);
#pragma GCC ivdep
    for (std::size_t k = 0; k < m; ++k)
      lane<Measure>(wall_, b, k, Vec3{nx[k], ny[k], nz[k]}, delta[k], mi[k], dt);
  }

  /// One lane of pass 2: relative velocity at the contact point, the law, and what pass 3 adds.
  template <bool Measure>
  CHUTE_INLINE static void lane(const ContactLaw<Tangential>& law, ContactBatch& b, std::size_t k,
                                const Vec3& nrm, double delta, double m_eff, double dt) noexcept {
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
      const Vec3 t_i = b.col(C::kRi)[k] * tq, t_j = b.col(C::kRj)[k] * tq;
      b.col(C::kTix)[k] = t_i.x, b.col(C::kTiy)[k] = t_i.y, b.col(C::kTiz)[k] = t_i.z;
      b.col(C::kTjx)[k] = t_j.x, b.col(C::kTjy)[k] = t_j.y, b.col(C::kTjz)[k] = t_j.z;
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

  /// Pass 3 for the pair lanes: forces and torques onto both grains, springs into the list.
  template <bool Measure>
  CHUTE_PASS static void scatter_pairs(const Particles& p, NeighbourList& nl, ContactBatch& b,
                                       std::size_t n, std::size_t hi, Vec3* F, Vec3* T, Vec3* BF,
                                       Vec3* BT, Partial* part, std::vector<ContactRecord>* records,
                                       double L, double W) noexcept {
    const std::uint32_t *const entry = b.entry.data(), *const gi = b.gi.data(),
                               *const gj = b.gj.data();
    const PairEntry* const E = nl.entries.data();
    Vec3* const H = nl.history.data();
    const double *const fx = b.col(C::kFx), *const fy = b.col(C::kFy), *const fz = b.col(C::kFz);
    const double *const tix = b.col(C::kTix), *const tiy = b.col(C::kTiy),
                        *const tiz = b.col(C::kTiz);
    const double *const tjx = b.col(C::kTjx), *const tjy = b.col(C::kTjy),
                        *const tjz = b.col(C::kTjz);
    const double *const hx = b.col(C::kHx), *const hy = b.col(C::kHy), *const hz = b.col(C::kHz);
    for (std::size_t k = 0; k < n; ++k) {
      const std::uint32_t e = entry[k];
      const std::size_t i = gi[k];
      const std::uint32_t j = gj[k];
      const Vec3 f{fx[k], fy[k], fz[k]};
      const bool own = j < hi;
      F[i] += f;
      (own ? F : BF)[j] -= f;
      if constexpr (Tangential::kHasTorque) {
        T[i] -= Vec3{tix[k], tiy[k], tiz[k]};
        (own ? T : BT)[j] -= Vec3{tjx[k], tjy[k], tjz[k]};
      }
      if constexpr (Tangential::kHasHistory) H[e] = Vec3{hx[k], hy[k], hz[k]};
      if constexpr (Measure) {
        ++part->pair_contacts;
        add_measured(part, b, k);
        if (records) {
          part->records.push_back(
              {std::uint32_t(i), std::int32_t(j), p.x[i], image(p.x[j], E[e], L, W), f});
        }
      }
    }
  }

  /// Pass 3, one wall lane.
  template <bool Measure>
  static void scatter_wall(const Particles& p, std::array<std::vector<Vec3>, 3>& history,
                           ContactBatch& b, std::size_t k, Vec3* F, Vec3* T, Partial* part,
                           std::vector<ContactRecord>* records) noexcept {
    const std::uint32_t w = b.entry[k];
    const std::size_t i = b.gi[k];
    const Vec3 f = get3(b, C::kFx, k);
    F[i] += f;
    if constexpr (Tangential::kHasTorque) T[i] -= get3(b, C::kTix, k);
    if constexpr (Tangential::kHasHistory) history[w][i] = get3(b, C::kHx, k);
    if constexpr (Measure) {
      part->wall_force[w] -= f;
      ++part->wall_contacts;
      add_measured(part, b, k);
      const double delta = b.col(C::kDelta)[k];
      if (records)
        part->records.push_back({std::uint32_t(i), -1 - std::int32_t(w), p.x[i],
                                 p.x[i] - (p.r[i] - delta) * get3(b, C::kDx, k), f});
    }
  }

  ContactLaw<Tangential> pair_, wall_;
  const char* name_;
};

/// Picks the compiled variant for the scene (the one place that lists them).
std::unique_ptr<ForceLoop> make_force_loop(const Scene& scene, const DerivedContacts& c);

} // namespace chute::dem
