// The cost of each diagnostic on a flowing state, one row per diagnostic (bench/diag_cost.sh).
//   chute_diag_cost RUN.h5 [--threads T] [--samples S] [--rounds R] [--set key=value]...
// The state is RUN.h5's checkpoint (a continuation, initial.run_file) under its own scene. Each
// round runs S sample intervals from that state once per case, interleaved: no diagnostics,
// each diagnostic alone, all four; the step with contact records a sample needs counts as the
// diagnostic's. A case's cost is the median over the rounds of (its wall - none's) / none's in
// the same round, so a load that drifts slowly cancels. Prints one "key value" line per number
// and a markdown table.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>
#include <vector>

#include "chute/common/error.hpp"
#include "chute/dem/contact/coefficients.hpp"
#include "chute/dem/diagnostics/diagnostics.hpp"
#include "chute/dem/io/h5.hpp"
#include "chute/dem/run_continuation.hpp"
#include "chute/dem/scene.hpp"
#include "chute/dem/simulation.hpp"

using namespace chute::dem;
using Clock = std::chrono::steady_clock;

namespace {

struct Case {
  std::string name;
  std::vector<std::string> diagnostics;
};

struct Timing {
  double wall = 0, in_sample = 0;
};

Timing run_case(const Scene& base, const DerivedContacts& c, const EngineState& state,
                const Case& cs, int samples, std::uint64_t steps_per_sample) {
  Scene s = base;
  s.diagnostics = cs.diagnostics;
  EngineState st = state;
  Particles grains = st.particles;
  Simulation sim(s, c, std::move(grains));
  sim.load_state(std::move(st));
  Diagnostics d(s);
  const bool want = !cs.diagnostics.empty();
  Timing t;
  const auto t0 = Clock::now();
  for (int k = 0; k < samples; ++k) {
    sim.run(steps_per_sample - 1);
    StepTally tally;
    std::vector<ContactRecord> rec;
    sim.step(&tally, want && d.needs_records() ? &rec : nullptr);
    if (want) {
      const auto s0 = Clock::now();
      d.sample(sim, tally, d.needs_records() ? &rec : nullptr);
      t.in_sample += std::chrono::duration<double>(Clock::now() - s0).count();
    }
  }
  t.wall = std::chrono::duration<double>(Clock::now() - t0).count();
  return t;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

} // namespace

int main(int argc, char** argv) try {
  if (argc < 2) {
    std::fprintf(stderr, "usage: chute_diag_cost RUN.h5 [--threads T] [--samples S] "
                         "[--rounds R] [--set key=value]...\n");
    return 2;
  }
  const std::string file = argv[1];
  int samples = 20, rounds = 3, threads = 1;
  std::vector<std::string> sets;
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    if (i + 1 >= argc) throw chute::InputError("option " + a + " needs a value");
    if (a == "--threads") threads = std::atoi(argv[++i]);
    else if (a == "--samples") samples = std::atoi(argv[++i]);
    else if (a == "--rounds") rounds = std::atoi(argv[++i]);
    else if (a == "--set") sets.push_back(argv[++i]);
    else throw chute::InputError("unknown option " + a);
  }
  std::string toml;
  {
    auto f = h5::open_file(file, false);
    auto g = h5::open_group(f.id(), "scene");
    toml = h5::read_text(g.id(), "toml");
  }
  sets.push_back("initial.run_file=\"" + file + "\"");
  sets.push_back("run.threads=" + std::to_string(threads));
  const Scene scene = parse_scene(toml, file, sets);
  const DerivedContacts c = derive_contacts(scene);
  ContinuationSource src;
  const EngineState state = load_continuation(scene, c.dt, src);
  const auto steps = static_cast<std::uint64_t>(std::max(1LL, std::llround(scene.sample_interval / c.dt)));
  const std::vector<Case> cases = {{"none", {}},
                                   {"fields", {"fields"}},
                                   {"profiles", {"profiles"}},
                                   {"order", {"order"}},
                                   {"boundaries", {"boundaries"}},
                                   {"all four", {"fields", "profiles", "order", "boundaries"}}};
  std::map<std::string, std::vector<double>> share, sample_ms, wall;
  for (int r = 0; r < rounds; ++r) {
    std::map<std::string, Timing> t;
    for (const Case& cs : cases) t[cs.name] = run_case(scene, c, state, cs, samples, steps);
    for (const Case& cs : cases) {
      share[cs.name].push_back((t[cs.name].wall - t["none"].wall) / t["none"].wall);
      sample_ms[cs.name].push_back(1e3 * t[cs.name].in_sample / samples);
      wall[cs.name].push_back(t[cs.name].wall);
    }
  }
  std::printf("file %s\ngrains %zu\nthreads %d\ndt %.6g\nsteps_per_sample %llu\nsamples %d\n"
              "rounds %d\n",
              file.c_str(), state.particles.size(), threads, c.dt,
              static_cast<unsigned long long>(steps), samples, rounds);
  for (const Case& cs : cases)
    std::printf("case %s wall_s %.4g extra %.4f sample_ms %.4g\n", cs.name.c_str(),
                median(wall[cs.name]), median(share[cs.name]), median(sample_ms[cs.name]));
  std::printf("\n| diagnostic | threads | wall of %d samples [s] | sample() [ms] | extra wall vs none "
              "(median of %d, min..max) |\n|---|---|---|---|---|\n",
              samples, rounds);
  for (const Case& cs : cases) {
    const auto& v = share[cs.name];
    std::printf("| %s | %d | %.3g | %.3g | %+.1f %% (%+.1f..%+.1f) |\n", cs.name.c_str(), threads,
                median(wall[cs.name]), median(sample_ms[cs.name]), 100 * median(v),
                100 * *std::min_element(v.begin(), v.end()),
                100 * *std::max_element(v.begin(), v.end()));
  }
  return 0;
} catch (const std::exception& e) {
  std::fprintf(stderr, "chute_diag_cost: %s\n", e.what());
  return 2;
}
