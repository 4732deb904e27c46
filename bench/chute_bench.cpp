// Bench driver for bench/lammps_compare.sh: builds/settles packings, runs the engine for a fixed
// number of steps and prints throughput and the physics check (contacts, V_L), one "key value"
// per line. Not part of the chute CLI: compiled by the script against the built chute_dem.
//   chute_bench coeffs  [overrides...]
//   chute_bench settle  OUT.data STEPS [overrides...]   (make_initial_packing, then STEPS steps)
//   chute_bench run     IN.data|- STEPS [overrides...]   ("-": make_initial_packing, unsettled)
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "chute/common/error.hpp"
#include "chute/dem/lammps_data.hpp"
#include "chute/dem/scene.hpp"
#include "chute/dem/simulation.hpp"

using namespace chute::dem;

static void print_coeffs(const DerivedContacts& c) {
  std::printf("dt %.17g\n", c.dt);
  for (auto [name, k] : {std::pair{"grain", &c.grain}, std::pair{"wall", &c.wall}})
    std::printf("%s_kn %.17g\n%s_gamma_n %.17g\n%s_kt %.17g\n%s_gamma_t %.17g\n%s_mu %.17g\n", name,
                k->kn, name, k->gamma_n, name, k->kt, name, k->gamma_t, name, k->mu);
}

int main(int argc, char** argv) try {
  if (argc < 2) throw chute::InputError("usage: chute_bench coeffs|settle|run ...");
  const std::string mode = argv[1];
  int first_override = mode == "coeffs" ? 2 : 4;
  if (argc < first_override) throw chute::InputError("missing arguments");
  std::vector<std::string> ov(argv + first_override, argv + argc);
  Scene scene = default_scene(ov);
  DerivedContacts c = derive_contacts(scene);
  if (mode == "coeffs") {
    print_coeffs(c);
    std::printf("N %zu\n", scene.grain_count());
    return 0;
  }
  const std::string file = argv[2];
  const std::uint64_t steps = std::strtoull(argv[3], nullptr, 10);
  Particles p =
      (mode == "run" && file != "-") ? read_lammps_data(file) : make_initial_packing(scene);
  const std::size_t n = p.size();
  Simulation sim(scene, c, std::move(p));
  const auto t0 = std::chrono::steady_clock::now();
  if (steps > 1) sim.run(steps - 1);
  StepTally tally;
  if (steps > 0) sim.step(&tally);
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (mode == "settle") {
    const auto& q = sim.particles();
    double zmax = 0;
    for (const auto& x : q.x) zmax = std::max(zmax, x.z);
    LammpsBox box{0, scene.length, 0, scene.width, 0, zmax + 2.0};
    // Wrap x (and periodic y) into the box: LAMMPS's read_data wants atoms inside it.
    Particles out = q;
    for (std::size_t i = 0; i < out.size(); ++i) {
      while (out.x[i].x < 0) out.x[i].x += scene.length, --out.img_x[i];
      while (out.x[i].x >= scene.length) out.x[i].x -= scene.length, ++out.img_x[i];
      if (scene.periodic_y) {
        while (out.x[i].y < 0) out.x[i].y += scene.width, --out.img_y[i];
        while (out.x[i].y >= scene.width) out.x[i].y -= scene.width, ++out.img_y[i];
      }
      out.img_x[i] = out.img_y[i] = 0;              // a fresh start for both codes
      out.id[i] = static_cast<std::int64_t>(i) + 1; // LAMMPS ids start at 1
    }
    write_lammps_data(file, out, box, "chute settled packing");
    std::printf("zmax %.6g\nKE %.6g\n", zmax, sim.kinetic_translational());
  }
  std::printf(
      "force_loop %s\nthreads %d\nN %zu\nsteps %llu\nseconds %.6g\nparticle_steps_per_s %.6g\n",
      sim.force_loop_name().c_str(), sim.threads(), n, (unsigned long long)steps, secs,
      double(n) * double(steps) / secs);
  std::printf("pair_contacts %zu\nwall_contacts %zu\nV_L %.8g\ntime %.8g\n", tally.pair_contacts,
              tally.wall_contacts, sim.mean_velocity_x(), sim.time());
  print_coeffs(c);
  return 0;
} catch (const chute::InputError& e) {
  std::fprintf(stderr, "chute_bench: %s\n", e.what());
  return 2;
}
