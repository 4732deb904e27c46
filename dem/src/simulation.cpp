#include "chute/dem/simulation.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>

#include "chute/common/error.hpp"
#include "chute/dem/lammps_data.hpp"
#include "chute/dem/spatial_order.hpp"
#include "chute/dem/units.hpp"
#include "force_loop.hpp"

namespace chute::dem {

Simulation::Simulation(Scene scene, DerivedContacts contacts, Particles initial)
    : scene_(std::move(scene)), contacts_(std::move(contacts)) {
  state_.particles = std::move(initial);
  box_ = {scene_.length, scene_.width, scene_.periodic_y};
  // Gravity g(sin th, 0, -cos th): x down the slope, z normal to the base.
  gravity_ = {std::sin(scene_.angle), 0.0, -std::cos(scene_.angle)};
  select_force_loop();
  threads_ = scene_.threads > 0 ? scene_.threads : omp_get_max_threads();
  work_ = std::make_unique<ThreadWork>();
  rebuild_list();
  compute_forces(nullptr, nullptr, 0.0); // the list was just built here
}

Simulation::~Simulation() = default;

void Simulation::select_force_loop() {
  loop_ = make_force_loop(scene_, contacts_, uniform_grain(state_.particles));
  rotation_ = loop_->has_torque();
}

std::string Simulation::force_loop_name() const {
  return loop_->name();
}

void Simulation::rebuild_list() {
  work_->release_list_arrays(); // remade by prepare_threads() for the new list
  if (spatial_order_due(state_, box_, scene_.skin)) spatial_order(state_, box_, scene_.skin);
  state_.list.rebuild(state_.particles, box_, scene_.skin, loop_->has_history(), threads_);
}

void Simulation::prepare_threads() {
  work_->prepare(state_.list, state_.particles.size(), threads_, scene_.near_skin);
  // The grains' cells for the drift's bounds, a list cell wide, from the rebuild positions.
  const std::vector<Vec3>& x0 = state_.list.x_at_rebuild;
  std::vector<std::uint16_t>& slab = work_->slab;
  if (x0.size() == state_.particles.size()) {
    const double h = NeighbourList::cell_size(state_.particles, state_.list.skin);
    slab.resize(x0.size());
    for (std::size_t i = 0; i < x0.size(); ++i)
      slab[i] =
          static_cast<std::uint16_t>(drift_cell(x0[i].y, x0[i].z, h, state_.list.drift_columns));
  } else {
    slab.clear();
  }
  work_for_rebuild_ = state_.list.rebuild_count;
}

void Simulation::compute_forces(StepTally* tally, std::vector<ContactRecord>* records,
                                double transverse_drift, const HalfKick* kick, bool refresh_near,
                                bool open_next) {
  if (work_for_rebuild_ != state_.list.rebuild_count) prepare_threads();
  ForceLoopContext ctx{state_,           box_, gravity_,     contacts_.dt, *work_,
                       transverse_drift, kick, refresh_near, open_next};
  loop_->compute(ctx, tally, records);
}

void Simulation::step(StepTally* tally, std::vector<ContactRecord>* records, bool leave_open) {
  Particles& p = state_.particles;
  const double h = 0.5 * contacts_.dt, dt = contacts_.dt;
  const int nt = threads_;
  // Velocity Verlet: half kick, drift, forces at the new positions, half kick. Grain by grain,
  // so splitting the loops among threads changes no bit. A step the last one opened
  // (leave_open) starts at its forces: the same operations on each grain, in the same order.
  const std::vector<Vec3>& x0 = state_.list.x_at_rebuild;
  const bool bounds = x0.size() == p.size();
  DriftBounds b;
  if (work_for_rebuild_ != state_.list.rebuild_count) prepare_threads();
  const ThreadWork& work = *work_;
  // The near list's bounds too, when it holds one.
  const bool near_bounds = bounds && work.near_valid;
  // One grain size: 1/m and 1/I are constants (the values every grain holds: the same bits).
  // The loop's grain decides, so the kicks take the force loop's path. Plain doubles, not a
  // HalfKick, go into the parallel region: GCC passes those by value, and a shared struct was
  // reloaded at every grain (12 % of a step).
  const UniformGrain* const grain = loop_->grain();
  const double hm = grain ? h * grain->inv_m : 0.0, hw = grain ? h * grain->inv_i : 0.0;
  if (opened_) {
    b = opened_bounds_;
    opened_ = false;
  } else {
    // One pass over the grains per half step (spins in the same pass: one sweep of memory,
    // not two); a scene without rotation has no spin code in its loops. Each thread takes the
    // grains of its force-loop range (ThreadWork), whose data are then in its own cache.
    const Drift drift{dt, bounds ? x0.data() : nullptr, near_bounds ? &work : nullptr,
                      bounds ? work.slab_of_grain() : nullptr};
    const auto first_half = [&]<bool Spin, bool Uniform>() {
#pragma omp parallel num_threads(nt) if (nt > 1)
      {
        const int tid = nt > 1 ? omp_get_thread_num() : 0;
        const int got = nt > 1 ? omp_get_num_threads() : 1;
        DriftBounds mine;
        work.for_grains_of(tid, got, [&](std::size_t i) {
          drift.apply(p, i, HalfKick{h, hm, hw}.template apply<Spin, Uniform>(p, i), mine);
        });
#pragma omp critical(chute_drift_bounds)
        b.merge(mine);
      }
    };
    // The four compiled first halves: with or without spins, one grain size or per-grain sizes.
    if (rotation_ && grain)
      first_half.template operator()<true, true>();
    else if (rotation_)
      first_half.template operator()<true, false>();
    else if (grain)
      first_half.template operator()<false, true>();
    else
      first_half.template operator()<false, false>();
  }
  const bool forced = forced_rebuild_ > 0 && (state_.step + 1) % forced_rebuild_ == 0;
  const bool surely_within =
      bounds && (state_.list.surely_within_skin(b.lo, b.hi, b.yz2) ||
                 (!work.slab.empty() && cells_surely_within(b, state_.list)));
  const bool rebuild =
      forced || (forced_rebuild_ == 0 && !surely_within && state_.list.needs_rebuild(p, nt));
  if (rebuild) rebuild_list();
  // How far any grain has moved across the channel since the list was built: the force loop's
  // walls' lists hold while that is below skin/2 (always, under the skin rule).
  const double transverse = rebuild  ? 0.0
                            : bounds ? std::sqrt(b.yz2)
                                     : std::numeric_limits<double>::infinity();
  // The near list holds unless the Verlet list was rebuilt (new entries, new blocks; its arrays
  // are freed then and not read) or some grain may have moved more than near_skin/2
  // since it was made.
  const bool near_holds =
      !rebuild && near_bounds && work.near_holds(b.near_lo, b.near_hi, b.near_yz2, p, x0, nt);
  // The second half kick: the force loop's, each thread on its own grains once their forces
  // are complete (no parallel region of its own; HalfKick::apply, as above), and with
  // leave_open the next step's first half after it.
  const HalfKick kick{h, hm, hw};
  compute_forces(tally, records, transverse, &kick, !near_holds, leave_open);
  if (leave_open) {
    opened_bounds_ = DriftBounds{};
    for (const DriftBounds& o : work_->opened) opened_bounds_.merge(o);
    opened_ = true;
  }
  ++state_.step;
  state_.time = time_at(state_.step);
}

void Simulation::run(std::uint64_t steps) {
  for (std::uint64_t s = 0; s < steps; ++s) step(nullptr, nullptr, s + 1 < steps);
}

double Simulation::kinetic_translational() const noexcept {
  const Particles& p = state_.particles;
  double e = 0;
  for (std::size_t i = 0; i < p.size(); ++i) e += 0.5 * p.m[i] * norm2(p.v[i]);
  return e;
}

double Simulation::kinetic_rotational() const noexcept {
  const Particles& p = state_.particles;
  double e = 0;
  for (std::size_t i = 0; i < p.size(); ++i) e += 0.5 * norm2(p.w[i]) / p.inv_i[i];
  return e;
}

double Simulation::potential_gravity() const noexcept {
  // Unwrapped positions: the streamwise drop is real work of gravity, not undone by the seam.
  const Particles& p = state_.particles;
  double e = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const Vec3 X{p.x[i].x + p.img_x[i] * box_.length, p.x[i].y + p.img_y[i] * box_.width, p.x[i].z};
    e -= p.m[i] * dot(gravity_, X);
  }
  return e;
}

double Simulation::mean_velocity_x() const noexcept {
  const Particles& p = state_.particles;
  double mv = 0, m = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    mv += p.m[i] * p.v[i].x;
    m += p.m[i];
  }
  return m > 0 ? mv / m : 0.0;
}

std::uint64_t Simulation::near_list_builds() const noexcept {
  return work_->near_made;
}

EngineState Simulation::save_state() const {
  if (opened_) throw std::logic_error("Simulation::save_state: the next step is open");
  return state_;
}

void Simulation::load_state(EngineState s) {
  if (s.particles.size() == 0) throw InputError("checkpoint holds no grains");
  state_ = std::move(s);
  opened_ = false;           // a saved state is a whole step's
  select_force_loop();       // the loaded grains decide whether they share one size
  work_for_rebuild_ = ~0ull; // a loaded list may carry any rebuild count
}

Particles make_initial_packing(const Scene& s) {
  const std::size_t n = s.grain_count();
  // A loose lattice, every site at least `a` from its neighbours, filled layer by layer from
  // the base; the last layer's sites are a random subset. Jitter and velocities are random.
  const double a = 1.1;
  const int nx = std::max(1, static_cast<int>(std::floor(s.length / a)));
  const double ax = s.length / nx;
  const double y0 = s.periodic_y ? 0.0 : 0.55;
  const double span_y = s.periodic_y ? s.width : s.width - 1.1;
  const int ny = s.periodic_y ? std::max(1, static_cast<int>(std::floor(s.width / a)))
                              : std::max(1, static_cast<int>(std::floor(span_y / a)) + 1);
  const double ay = s.periodic_y ? s.width / ny : (ny > 1 ? span_y / (ny - 1) : 0.0);
  const std::size_t per_layer = static_cast<std::size_t>(nx) * ny;
  const double az = a;
  std::mt19937_64 rng(s.seed);
  auto uniform = [&] { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }; // portable [0,1)
  auto normal = [&] { // Box-Muller from the portable uniform: same numbers on every platform
    const double u1 = 1.0 - uniform(), u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * kPi * u2);
  };
  const double jitter = 0.5 * (std::min({ax, az, s.periodic_y ? ay : a}) - 1.0) * 0.9;
  std::vector<std::size_t> order(per_layer);
  Particles p;
  std::size_t placed = 0;
  for (std::size_t layer = 0; placed < n; ++layer) {
    for (std::size_t k = 0; k < per_layer; ++k) order[k] = k;
    const std::size_t take = std::min(per_layer, n - placed);
    if (take < per_layer) // partial top layer: a random subset (Fisher-Yates with our uniform)
      for (std::size_t k = per_layer - 1; k > 0; --k)
        std::swap(order[k], order[static_cast<std::size_t>(uniform() * (k + 1))]);
    std::sort(order.begin(), order.begin() + static_cast<std::ptrdiff_t>(take));
    for (std::size_t q = 0; q < take; ++q) {
      const std::size_t site = order[q];
      const int ix = static_cast<int>(site % nx), iy = static_cast<int>(site / nx);
      Vec3 pos{(ix + 0.5) * ax, y0 + iy * ay + (s.periodic_y ? 0.5 * ay : 0.0), 0.55 + layer * az};
      pos.x += jitter * (2 * uniform() - 1);
      pos.y += (s.periodic_y || ny > 1 ? jitter : 0.0) * (2 * uniform() - 1);
      pos.z += jitter * (2 * uniform() - 1);
      const double sd = s.initial_speed / std::sqrt(3.0);
      const Vec3 vel{sd * normal(), sd * normal(), sd * normal()};
      p.add(static_cast<std::int64_t>(placed), pos, 0.5, 1.0, vel);
      ++placed;
    }
  }
  // No net momentum at the start: a bed on a flat base without rolling resistance would
  // otherwise keep rolling as a whole at its initial mean velocity.
  Vec3 mean{};
  for (const auto& v : p.v) mean += v;
  mean *= 1.0 / static_cast<double>(p.size());
  if (p.size() > 1)
    for (auto& v : p.v) v -= mean;
  return p;
}

} // namespace chute::dem

namespace chute::dem {

Particles initial_particles(const Scene& s) {
  if (s.lammps_data.empty()) return make_initial_packing(s);
  LammpsBox box;
  Particles p = read_lammps_data(s.lammps_data, &box);
  // The data file must describe this scene's channel: grains inside the walls, above the base.
  for (std::size_t i = 0; i < p.size(); ++i) {
    const Vec3& x = p.x[i];
    const bool inside_y = x.y >= 0.0 && x.y <= s.width; // walls, or one period in y
    if (!(x.z >= 0.0) || !inside_y || !std::isfinite(x.x))
      throw InputError(s.lammps_data + ": atom " + std::to_string(p.id[i]) + " at (" +
                       std::to_string(x.x) + ", " + std::to_string(x.y) + ", " +
                       std::to_string(x.z) + ") is outside the scene's channel (0 <= y <= W = " +
                       std::to_string(s.width) + ", z >= 0)");
  }
  if (std::fabs((box.xhi - box.xlo) - s.length) > 1e-9 * s.length)
    throw InputError(s.lammps_data + ": box length " + std::to_string(box.xhi - box.xlo) +
                     " differs from geometry.length = " + std::to_string(s.length));
  return p;
}

} // namespace chute::dem
