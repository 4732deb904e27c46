// Bench driver for bench/lammps_compare.sh: settles packings, runs the engine for a fixed number
// of steps and prints throughput, the physics check (contacts, V_L) and a phase profile, one
// "key value" per line. Not part of the chute CLI: compiled against the built chute_dem (as the
// CMake target in bench/CMakeLists.txt, or by the script with g++).
//   chute_bench coeffs  [overrides...]
//   chute_bench settle  OUT.data MAX_STEPS [--ke KE] [overrides...]
//       make_initial_packing, then steps in chunks of 1000 until the kinetic energy per grain
//       (translational + rotational) is below KE (default 1e-6 m g D) or MAX_STEPS is reached;
//       writes the packing as a LAMMPS data file (atom_style sphere), the start of both codes.
//   chute_bench run     IN.data|- STEPS [options] [overrides...]   ("-": make_initial_packing)
//       --replicate-x K  K copies of the data file's packing along x (L = K * box length): the
//                        same per-grain work at K times the grains (O(N) sweep)
//       --every K        print "series step time V_L pair_contacts wall_contacts" every K steps
//       --perturb A      add Gaussian velocities of rms A per component (noise ensemble)
//       --seed S         seed of --perturb (default 1)
//       --repeat R       run the STEPS R times from the same start (state restored in memory)
//                        and report the median time: short runs of small systems timed reliably
//       --rebuild-every K  rebuild the Verlet list every K steps whatever the skin says: a
//                        short run from rest rebuilds never, a flow does, and the rebuild holds
//                        the old and the new list at once (peak memory)
//       --profile R      after the run, time R force evaluations and R list rebuilds on the
//                        final state (the hot-loop cost per contact) and split the run's time
//                        into force loop, list rebuilds and the rest (integration)
// Overrides are scene keys, `dotted.key=value` with TOML values, as `chute dem run --set`.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <random>
#include <string>
#include <vector>

#include "chute/common/error.hpp"
#include "chute/common/malloc_policy.hpp"
#include "chute/dem/lammps_data.hpp"
#include "chute/dem/scene.hpp"
#include "chute/dem/simulation.hpp"
#include "force_loop.hpp" // dem/src: the engine's private force-loop interface, for --profile

using namespace chute::dem;
using Clock = std::chrono::steady_clock;

namespace {

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

/// Process CPU time (all threads): on a shared machine, CPU time / (wall time x threads) below
/// ~0.95 says the timing was contended, and the profile's shares are taken in CPU time.
double cpu_seconds() {
  return double(std::clock()) / CLOCKS_PER_SEC;
}

void print_coeffs(const DerivedContacts& c) {
  std::printf("dt %.17g\n", c.dt);
  for (auto [name, k] : {std::pair{"grain", &c.grain}, std::pair{"wall", &c.wall}})
    std::printf("%s_kn %.17g\n%s_gamma_n %.17g\n%s_kt %.17g\n%s_gamma_t %.17g\n%s_mu %.17g\n", name,
                k->kn, name, k->gamma_n, name, k->kt, name, k->gamma_t, name, k->mu);
}

struct Options {
  std::uint64_t replicate_x = 1, every = 0, seed = 1, profile = 0, repeat = 1, rebuild_every = 0;
  double perturb = 0, ke = 1e-6;
  std::vector<std::string> overrides;
};

Options parse_options(int argc, char** argv, int first) {
  Options o;
  for (int a = first; a < argc; ++a) {
    const std::string s = argv[a];
    if (s.rfind("--", 0) != 0) {
      o.overrides.push_back(s);
      continue;
    }
    if (a + 1 >= argc) throw chute::InputError(s + " needs a value");
    const char* v = argv[++a];
    char* end = nullptr;
    const double d = std::strtod(v, &end);
    if (end == v || *end != '\0' || !(d >= 0))
      throw chute::InputError(s + " = '" + v + "': expected a number >= 0");
    if (s == "--replicate-x" && d >= 1)
      o.replicate_x = static_cast<std::uint64_t>(d);
    else if (s == "--every")
      o.every = static_cast<std::uint64_t>(d);
    else if (s == "--seed")
      o.seed = static_cast<std::uint64_t>(d);
    else if (s == "--profile")
      o.profile = static_cast<std::uint64_t>(d);
    else if (s == "--repeat" && d >= 1)
      o.repeat = static_cast<std::uint64_t>(d);
    else if (s == "--rebuild-every" && d >= 1)
      o.rebuild_every = static_cast<std::uint64_t>(d);
    else if (s == "--perturb")
      o.perturb = d;
    else if (s == "--ke")
      o.ke = d;
    else
      throw chute::InputError("unknown option " + s + " (or a value out of range)");
  }
  return o;
}

double kinetic(const Simulation& sim) {
  return sim.kinetic_translational() + sim.kinetic_rotational();
}

/// K copies of a packing along x, each shifted by one box length: a packing periodic in x stays
/// one (the seams match), so every copy does the same work as the original.
Particles replicate_x(const Particles& p, std::uint64_t k, double length) {
  Particles q = p;
  for (std::uint64_t c = 1; c < k; ++c)
    for (std::size_t i = 0; i < p.size(); ++i) {
      const Vec3 x{p.x[i].x + double(c) * length, p.x[i].y, p.x[i].z};
      q.add(static_cast<std::int64_t>(c * p.size() + i) + 1, x, p.r[i], p.m[i], p.v[i]);
      q.w.back() = p.w[i];
    }
  return q;
}

/// Times the force loop alone (R calls on a frozen copy of the final state) and the list rebuild
/// alone (R rebuilds), so the run's time splits into force loop / rebuilds / the rest.
void profile(const Simulation& sim, const Scene& scene, const DerivedContacts& c,
             std::uint64_t reps, std::uint64_t steps, std::uint64_t rebuilds,
             double run_cpu_seconds) {
  EngineState st = sim.save_state();
  auto loop = make_force_loop(scene, c, uniform_grain(st.particles));
  const int nt = sim.threads();
  const std::size_t n = st.particles.size();
  const Periodicity box = sim.box();
  const Vec3 g = sim.gravity();
  ThreadWork work;
  work.prepare(st.list, n, nt, scene.near_skin);
  // The drift across the channel since the list was built, as Simulation::step gives it.
  double yz2 = 0;
  for (std::size_t i = 0; i < n && st.list.x_at_rebuild.size() == n; ++i) {
    const Vec3 d = st.particles.x[i] - st.list.x_at_rebuild[i];
    yz2 = std::max(yz2, d.y * d.y + d.z * d.z);
  }
  ForceLoopContext ctx{st, box, g, c.dt, work, std::sqrt(yz2)};
  StepTally tally;
  loop->compute(ctx, &tally, nullptr); // makes the near list, which holds on the frozen state
  ctx.refresh_near = false;
  const std::size_t contacts = tally.pair_contacts + tally.wall_contacts;
  const std::size_t entries = st.list.entries.size();
  std::size_t near_entries = 0;
  for (std::uint32_t c : work.near_count) near_entries += c;
  std::printf("profile_near_entries %zu\n", work.near_valid ? near_entries : entries);
  // CPU time divided by the threads: the wall time of an uncontended run.
  double c0 = cpu_seconds();
  for (std::uint64_t r = 0; r < reps; ++r) loop->compute(ctx, nullptr, nullptr);
  const double t_force = (cpu_seconds() - c0) / double(reps) / double(nt);
  Particles q = st.particles;
  NeighbourList nl = st.list;
  c0 = cpu_seconds();
  for (std::uint64_t r = 0; r < reps; ++r) nl.rebuild(q, box, scene.skin, loop->has_history(), nt);
  const double t_rebuild = (cpu_seconds() - c0) / double(reps);
  const double run_seconds = run_cpu_seconds / double(nt);
  const double force_share = t_force * double(steps) / run_seconds;
  const double rebuild_share = t_rebuild * double(rebuilds) / run_seconds;
  std::printf("profile_contacts %zu\nprofile_pair_contacts %zu\nprofile_wall_contacts %zu\n",
              contacts, tally.pair_contacts, tally.wall_contacts);
  std::printf("profile_list_entries %zu\nprofile_force_seconds_per_call %.6g\n", entries, t_force);
  std::printf("ns_per_contact %.6g\nns_per_list_entry %.6g\nns_per_grain_force %.6g\n",
              1e9 * t_force / double(std::max<std::size_t>(contacts, 1)),
              1e9 * t_force / double(std::max<std::size_t>(entries, 1)), 1e9 * t_force / double(n));
  std::printf("profile_rebuild_seconds %.6g\nns_per_grain_rebuild %.6g\nrebuilds %llu\n", t_rebuild,
              1e9 * t_rebuild / double(n), (unsigned long long)rebuilds);
  std::printf("share_force_loop %.4g\nshare_rebuild %.4g\nshare_rest %.4g\n", force_share,
              rebuild_share, 1.0 - force_share - rebuild_share);
}

} // namespace

int main(int argc, char** argv) try {
  chute::fix_mmap_threshold(); // as chute itself: the peak memory the bench reports is chute's
  if (argc < 2) throw chute::InputError("usage: chute_bench coeffs|settle|run ...");
  const std::string mode = argv[1];
  if (mode != "coeffs" && mode != "settle" && mode != "run")
    throw chute::InputError("unknown mode '" + mode + "' (coeffs, settle, run)");
  const int first = mode == "coeffs" ? 2 : 4;
  if (argc < first) throw chute::InputError("missing arguments");
  Options opt = parse_options(argc, argv, first);
  if (mode == "coeffs") {
    Scene scene = default_scene(opt.overrides);
    print_coeffs(derive_contacts(scene));
    std::printf("N %zu\n", scene.grain_count());
    return 0;
  }
  const std::string file = argv[2];
  const std::uint64_t steps = std::strtoull(argv[3], nullptr, 10);
  Particles p;
  LammpsBox box;
  const bool from_file = mode == "run" && file != "-";
  if (from_file) {
    p = read_lammps_data(file, &box);
    if (opt.replicate_x > 1) p = replicate_x(p, opt.replicate_x, box.xhi - box.xlo);
  }
  Scene scene = default_scene(opt.overrides);
  if (from_file) {
    const double want = double(opt.replicate_x) * (box.xhi - box.xlo);
    if (std::fabs(scene.length - want) > 1e-9 * want)
      throw chute::InputError("geometry.length = " + std::to_string(scene.length) +
                              " but the data file gives " + std::to_string(want) +
                              " (box length x --replicate-x)");
  } else {
    p = make_initial_packing(scene);
  }
  if (opt.perturb > 0) {
    std::mt19937_64 rng(opt.seed);
    std::normal_distribution<double> normal(0.0, opt.perturb);
    for (auto& v : p.v) v += Vec3{normal(rng), normal(rng), normal(rng)};
  }
  DerivedContacts c = derive_contacts(scene);
  const std::size_t n = p.size();
  Simulation sim(scene, c, std::move(p));
  if (opt.rebuild_every) sim.set_forced_rebuild_interval(opt.rebuild_every);
  const std::uint64_t rebuilds0 = sim.neighbour_list().rebuild_count;
  StepTally tally;
  std::uint64_t done = 0;
  double run_seconds = 0; // median over --repeat passes (0: the elapsed time below)
  const auto t0 = Clock::now();
  const double cpu0 = cpu_seconds();
  if (mode == "settle") {
    // Chunks of 1000 steps until the bed is at rest (or MAX_STEPS).
    while (done < steps) {
      const std::uint64_t chunk = std::min<std::uint64_t>(1000, steps - done);
      sim.run(chunk);
      done += chunk;
      if (kinetic(sim) / double(n) < opt.ke) break;
    }
    tally = StepTally{};
    sim.step(&tally);
    ++done;
  } else if (opt.every > 0) {
    for (std::uint64_t s = 1; s <= steps; ++s) {
      const bool m = s % opt.every == 0 || s == steps;
      if (m) tally = StepTally{};
      sim.step(m ? &tally : nullptr);
      if (m)
        std::printf("series %llu %.8g %.10g %zu %zu\n", (unsigned long long)s, sim.time(),
                    sim.mean_velocity_x(), tally.pair_contacts, tally.wall_contacts);
    }
    done = steps;
  } else {
    const EngineState start = opt.repeat > 1 ? sim.save_state() : EngineState{};
    std::vector<double> times;
    for (std::uint64_t r = 0; r < opt.repeat; ++r) {
      if (r > 0) sim.load_state(start);
      const auto t1 = Clock::now();
      if (steps > 1) sim.run(steps - 1);
      tally = StepTally{};
      if (steps > 0) sim.step(&tally);
      times.push_back(seconds_since(t1));
    }
    std::sort(times.begin(), times.end());
    run_seconds = times[times.size() / 2];
    done = steps;
  }
  const double secs = run_seconds > 0 ? run_seconds : seconds_since(t0);
  const double cpu = (cpu_seconds() - cpu0) / double(opt.repeat); // mean per pass
  if (mode == "settle") {
    const auto& q = sim.particles();
    double zmax = 0;
    for (const auto& x : q.x) zmax = std::max(zmax, x.z);
    LammpsBox out_box{0, scene.length, 0, scene.width, 0, zmax + 2.0};
    // Wrap x (and periodic y) into the box: LAMMPS's read_data wants atoms inside it.
    Particles out = q;
    for (std::size_t i = 0; i < out.size(); ++i) {
      while (out.x[i].x < 0) out.x[i].x += scene.length;
      while (out.x[i].x >= scene.length) out.x[i].x -= scene.length;
      if (scene.periodic_y) {
        while (out.x[i].y < 0) out.x[i].y += scene.width;
        while (out.x[i].y >= scene.width) out.x[i].y -= scene.width;
      }
      out.img_x[i] = out.img_y[i] = 0;              // a fresh start for both codes
      out.id[i] = static_cast<std::int64_t>(i) + 1; // LAMMPS ids start at 1
    }
    write_lammps_data(file, out, out_box, "chute settled packing");
    std::printf("zmax %.6g\nsettle_steps %llu\nsettled %d\ncontacts_per_grain %.4g\n", zmax,
                (unsigned long long)done, kinetic(sim) / double(n) < opt.ke ? 1 : 0,
                2.0 * double(tally.pair_contacts) / double(n));
  }
  std::printf(
      "force_loop %s\nthreads %d\nN %zu\nsteps %llu\nseconds %.6g\nparticle_steps_per_s %.6g\n",
      sim.force_loop_name().c_str(), sim.threads(), n, (unsigned long long)done, secs,
      double(n) * double(done) / secs);
  std::printf("cpu_seconds %.6g\ncpu_use %.4g\n", cpu, cpu / (secs * double(sim.threads())));
  // With --repeat: the rebuilds of the last pass (a restored state restores the count), the near
  // lists of all.
  std::printf("list_rebuilds %llu\nnear_list_builds %llu\n",
              (unsigned long long)(sim.neighbour_list().rebuild_count - rebuilds0),
              (unsigned long long)sim.near_list_builds());
  std::printf("pair_contacts %zu\nwall_contacts %zu\nV_L %.10g\ntime %.8g\nKE_per_grain %.6g\n",
              tally.pair_contacts, tally.wall_contacts, sim.mean_velocity_x(), sim.time(),
              kinetic(sim) / double(n));
  print_coeffs(c);
  if (mode == "run" && opt.profile > 0)
    profile(sim, scene, c, opt.profile, done, sim.neighbour_list().rebuild_count - rebuilds0, cpu);
  return 0;
} catch (const chute::InputError& e) {
  std::fprintf(stderr, "chute_bench: %s\n", e.what());
  return 2;
} catch (const std::exception& e) {
  std::fprintf(stderr, "chute_bench: %s\n", e.what());
  return 1;
}
