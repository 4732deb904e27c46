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

/// How the grains are shared among threads: contiguous index ranges of about equal estimated
/// cost (list entries, touching pairs and walls), cut again after every list rebuild. Each pair is
/// listed once, with j > i, so a thread writes the forces of its own range directly and those of
/// partners beyond its range into its own buffer; after a barrier every thread adds the earlier
/// threads' buffers into its range, in thread order, and zeroes them again. Deterministic for a
/// thread count; nothing of it is used with one thread, where the loop writes the forces directly.
struct ThreadWork {
  int threads = 1;
  std::vector<std::size_t> begin;      ///< threads + 1 range bounds
  std::vector<std::size_t> reach;      ///< per thread: 1 + the largest partner index it lists
  std::vector<std::vector<Vec3>> f, t; ///< per-thread buffers, zero between evaluations
  std::vector<std::uint64_t> cost;     ///< estimated cost per grain (threads > 1)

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
    if (threads == 1 || n == 0) {
      f.clear();
      t.clear();
      return;
    }
    // Cost in units of a list entry that is not touching (measured on the settled chute bed:
    // ~5 ns per such entry, ~75 ns per contact): a touching pair or wall costs ~15 entries, the
    // three wall checks of every grain ~2. Touching is judged at the rebuild positions.
    constexpr std::uint64_t kContact = 14, kPerGrain = 2;
    const std::vector<Vec3>& x = nl.x_at_rebuild;
    const bool positions = x.size() == n; // always, once the list has been built
    const bool walls = !box.periodic_y;
    cost.assign(n, 0);
    std::uint64_t total = 0;
    for (std::size_t i = 0; i < n; ++i) {
      std::uint64_t c = kPerGrain + (nl.offsets[i + 1] - nl.offsets[i]);
      for (std::uint32_t e = nl.offsets[i]; positions && e < nl.offsets[i + 1]; ++e) {
        const PairEntry& en = nl.entries[e];
        const Vec3 d{x[i].x - x[en.j].x - en.sx * box.length,
                     x[i].y - x[en.j].y - en.sy * box.width, x[i].z - x[en.j].z};
        const double rs = p.r[i] + p.r[en.j];
        c += kContact * (norm2(d) < rs * rs);
      }
      if (positions)
        c += kContact *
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
    struct Partial {
      std::array<Vec3, 3> wall_force{};
      std::size_t pair_contacts = 0, wall_contacts = 0;
      double max_overlap = 0, elastic = 0, dissipated = 0;
      std::vector<ContactRecord> records;
    };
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
      double* diss = nullptr;
      if constexpr (Measure) diss = &part->dissipated;
      for (std::size_t i = lo; i < hi; ++i) {
        F[i] = p.m[i] * ctx.gravity;
        T[i] = Vec3{};
      }

      for (std::size_t i = lo; i < hi; ++i) {
        const Vec3 xi = p.x[i], vi = p.v[i], wi = p.w[i];
        const double ri = p.r[i], mi = p.m[i];
        for (std::uint32_t e = nl.offsets[i]; e < nl.offsets[i + 1]; ++e) {
          const PairEntry& en = nl.entries[e];
          const std::uint32_t j = en.j;
          const Vec3 xj{p.x[j].x + en.sx * L, p.x[j].y + en.sy * W, p.x[j].z};
          const Vec3 d = xi - xj;
          const double r2 = norm2(d);
          const double rsum = ri + p.r[j];
          if (r2 >= rsum * rsum) {
            if constexpr (Tangential::kHasHistory) nl.history[e] = Vec3{};
            continue;
          }
          const double dist = std::sqrt(r2);
          const Vec3 nrm = (1.0 / dist) * d;
          const double delta = rsum - dist;
          const double m_eff = mi * p.m[j] / (mi + p.m[j]);
          const Vec3 v_rel = vi - p.v[j] - cross(ri * wi + p.r[j] * p.w[j], nrm);
          Vec3* xi_hist = nullptr;
          if constexpr (Tangential::kHasHistory) xi_hist = &nl.history[e];
          const ContactForce cf = pair_.evaluate(nrm, delta, v_rel, m_eff, dt, xi_hist, diss);
          const bool own = j < hi;
          F[i] += cf.total;
          (own ? F : BF)[j] -= cf.total;
          if constexpr (Tangential::kHasTorque) {
            const Vec3 tq = cross(nrm, cf.tangential);
            T[i] -= ri * tq;
            (own ? T : BT)[j] -= p.r[j] * tq;
          }
          if constexpr (Measure) {
            ++part->pair_contacts;
            part->max_overlap = std::max(part->max_overlap, delta);
            part->elastic += pair_.normal.elastic_energy(delta);
            if constexpr (Tangential::kHasHistory)
              part->elastic += pair_.tangential.elastic_energy(*xi_hist);
            if (records)
              part->records.push_back({std::uint32_t(i), std::int32_t(j), xi, xj, cf.total});
          }
        }
        // Walls: bodies of infinite radius and mass at rest, the same law with its own constants.
        wall_contact<Measure>(p, i, kBase, Vec3{0, 0, 1}, ri - xi.z, F, T, diss, part, records,
                              ctx.state.wall_history, dt);
        if constexpr (SideWalls) {
          wall_contact<Measure>(p, i, kWallLow, Vec3{0, 1, 0}, ri - xi.y, F, T, diss, part, records,
                                ctx.state.wall_history, dt);
          wall_contact<Measure>(p, i, kWallHigh, Vec3{0, -1, 0}, ri - (W - xi.y), F, T, diss, part,
                                records, ctx.state.wall_history, dt);
        }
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

  template <bool Measure, class Part>
  void wall_contact(Particles& p, std::size_t i, int wall, const Vec3& nrm, double delta, Vec3* F,
                    Vec3* T, double* diss, Part* part, std::vector<ContactRecord>* records,
                    std::array<std::vector<Vec3>, 3>& wall_history, double dt) noexcept {
    Vec3* xi_hist = nullptr;
    if constexpr (Tangential::kHasHistory) xi_hist = &wall_history[wall][i];
    if (delta <= 0.0) {
      if constexpr (Tangential::kHasHistory) *xi_hist = Vec3{};
      return;
    }
    const double ri = p.r[i];
    const Vec3 v_rel = p.v[i] - cross(ri * p.w[i], nrm); // R_wall omega_wall = 0, v_wall = 0
    const ContactForce cf = wall_.evaluate(nrm, delta, v_rel, p.m[i], dt, xi_hist, diss);
    F[i] += cf.total;
    if constexpr (Tangential::kHasTorque) T[i] -= ri * cross(nrm, cf.tangential);
    if constexpr (Measure) {
      part->wall_force[wall] -= cf.total;
      ++part->wall_contacts;
      part->max_overlap = std::max(part->max_overlap, delta);
      part->elastic += wall_.normal.elastic_energy(delta);
      if constexpr (Tangential::kHasHistory)
        part->elastic += wall_.tangential.elastic_energy(*xi_hist);
      if (records)
        part->records.push_back(
            {std::uint32_t(i), -1 - wall, p.x[i], p.x[i] - (ri - delta) * nrm, cf.total});
    }
  }

  ContactLaw<Tangential> pair_, wall_;
  const char* name_;
};

/// Picks the compiled variant for the scene (the one place that lists them).
std::unique_ptr<ForceLoop> make_force_loop(const Scene& scene, const DerivedContacts& c);

} // namespace chute::dem
