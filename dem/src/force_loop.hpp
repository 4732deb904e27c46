#pragma once
// The force loop, compiled once per combination of effects. A variant without tangential
// history stores none and computes no torques; a variant without side walls has no wall code.
// Selection happens once at setup (force_loop_registry.cpp); nothing checks flags per contact.
#include <omp.h>

#include <algorithm>
#include <cmath>

#include "chute/dem/contact/contact_law.hpp"
#include "chute/dem/simulation.hpp"

namespace chute::dem {

struct ForceLoopContext {
  EngineState& state;
  const Periodicity& box;
  const Vec3& gravity;
  double dt;
  int threads;
  std::vector<std::vector<Vec3>>& thread_f; // per-thread force/torque buffers (threads > 1)
  std::vector<std::vector<Vec3>>& thread_t;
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
    if (tally || records) run<true>(ctx, tally, records);
    else run<false>(ctx, nullptr, nullptr);
  }

private:
  template <bool Measure>
  void run(ForceLoopContext& ctx, StepTally* tally, std::vector<ContactRecord>* records) {
    Particles& p = ctx.state.particles;
    NeighbourList& nl = ctx.state.list;
    const std::size_t n = p.size();
    const int nt = ctx.threads;
    for (std::size_t i = 0; i < n; ++i) {
      p.f[i] = p.m[i] * ctx.gravity;
      p.t[i] = Vec3{};
    }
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

#pragma omp parallel num_threads(nt)
    {
      const int tid = omp_get_thread_num();
      Vec3* F = nt > 1 ? ctx.thread_f[tid].data() : p.f.data();
      Vec3* T = nt > 1 ? ctx.thread_t[tid].data() : p.t.data();
      if (nt > 1) {
        std::fill(ctx.thread_f[tid].begin(), ctx.thread_f[tid].end(), Vec3{});
        std::fill(ctx.thread_t[tid].begin(), ctx.thread_t[tid].end(), Vec3{});
      }
      [[maybe_unused]] Partial* part = Measure ? &partial[tid] : nullptr;
      double* diss = nullptr;
      if constexpr (Measure) diss = &part->dissipated;

#pragma omp for schedule(static)
      for (std::size_t i = 0; i < n; ++i) {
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
          F[i] += cf.total;
          F[j] -= cf.total;
          if constexpr (Tangential::kHasTorque) {
            const Vec3 tq = cross(nrm, cf.tangential);
            T[i] -= ri * tq;
            T[j] -= p.r[j] * tq;
          }
          if constexpr (Measure) {
            ++part->pair_contacts;
            part->max_overlap = std::max(part->max_overlap, delta);
            part->elastic += pair_.normal.elastic_energy(delta);
            if constexpr (Tangential::kHasHistory)
              part->elastic += pair_.tangential.elastic_energy(*xi_hist);
            if (records) part->records.push_back({std::uint32_t(i), std::int32_t(j), xi, xj, cf.total});
          }
        }
        // Walls: bodies of infinite radius and mass at rest, the same law with its own constants.
        wall_contact<Measure>(p, i, kBase, Vec3{0, 0, 1}, ri - xi.z, F, T, diss, part, records,
                              ctx.state.wall_history, dt);
        if constexpr (SideWalls) {
          wall_contact<Measure>(p, i, kWallLow, Vec3{0, 1, 0}, ri - xi.y, F, T, diss, part,
                                records, ctx.state.wall_history, dt);
          wall_contact<Measure>(p, i, kWallHigh, Vec3{0, -1, 0}, ri - (W - xi.y), F, T, diss,
                                part, records, ctx.state.wall_history, dt);
        }
      }
      if (nt > 1) {
#pragma omp barrier
#pragma omp for schedule(static)
        for (std::size_t i = 0; i < n; ++i)
          for (int k = 0; k < nt; ++k) {
            p.f[i] += ctx.thread_f[k][i];
            p.t[i] += ctx.thread_t[k][i];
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
      if constexpr (Tangential::kHasHistory) part->elastic += wall_.tangential.elastic_energy(*xi_hist);
      if (records)
        part->records.push_back({std::uint32_t(i), -1 - wall, p.x[i], p.x[i] - (ri - delta) * nrm, cf.total});
    }
  }

  ContactLaw<Tangential> pair_, wall_;
  const char* name_;
};

/// Picks the compiled variant for the scene (the one place that lists them).
std::unique_ptr<ForceLoop> make_force_loop(const Scene& scene, const DerivedContacts& c);

} // namespace chute::dem
