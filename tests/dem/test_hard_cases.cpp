// Hard cases stay numerically stable.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdlib>

#include "test_helpers.hpp"

using namespace chute;
using test::operator+;

namespace {
std::vector<std::string> extra_settle() {
  std::vector<std::string> out;
  if (const char* e = std::getenv("SETTLE_EXTRA")) {
    std::string v = e;
    std::size_t a = 0;
    while (a < v.size()) {
      auto b = v.find(',', a);
      if (b == std::string::npos) b = v.size();
      out.push_back(v.substr(a, b - a));
      a = b + 1;
    }
  }
  return out;
}
} // namespace

TEST_CASE("a dense packing settled on a horizontal base comes to rest and holds without creep",
          "[dem][hard]") {
  const auto s = test::scene(test::small_box(6, 3.0, 0) +
                             std::vector<std::string>{"initial.speed=0.2"} + extra_settle());
  dem::Simulation sim(s, dem::derive_contacts(s), dem::make_initial_packing(s));
  const double n = static_cast<double>(sim.particles().size());
  auto ke = [&] { return (sim.kinetic_translational() + sim.kinetic_rotational()) / n; };
  // A flat frictional base has no rolling or spinning resistance: a rattler in the bottom
  // layer, touching only the base, rolls freely or spins about the base normal and keeps its
  // energy (seen: one grain of 206 spinning at 0.3 sqrt(g/D) for millions of steps), and it
  // jostles its few neighbours now and then. So the packing's rest is judged by its
  // 95th-percentile grain (the spinner and its neighbours are ~3 % of this bed), and its
  // holding by the displacements below.
  auto ke_p95 = [&] {
    const auto& p = sim.particles();
    std::vector<double> e(p.size());
    for (std::size_t i = 0; i < p.size(); ++i)
      e[i] = 0.5 * p.m[i] * norm2(p.v[i]) + 0.5 * norm2(p.w[i]) / p.inv_i[i];
    std::sort(e.begin(), e.end());
    return e[e.size() * 95 / 100];
  };
  std::uint64_t steps = 0;
  // Settle well below the hold bound, so the hold tests the packing and not where the decay of
  // the last rattler happened to be when the loop stopped.
  while (ke_p95() > 2e-9 && steps < 3'000'000) {
    sim.run(1000);
    steps += 1000;
  }
  INFO("settled after " << steps << " steps, KE of the 95th-percentile grain " << ke_p95()
                        << ", mean per grain " << ke());
  REQUIRE(ke_p95() < 2e-9);
  // Mechanical energy (kinetic, gravitational, elastic in the springs) after a measured step.
  const auto energy = [&] {
    dem::StepTally t;
    sim.step(&t);
    return n * ke() + sim.potential_gravity() + t.elastic_energy;
  };
  const auto x0 = sim.particles().x;
  const double e0 = energy();
  double worst_ke = 0, worst_mean = 0, rise = -1e300;
  for (int k = 0; k < 100; ++k) {
    sim.run(999);
    rise = std::max(rise, energy() - e0);
    worst_ke = std::max(worst_ke, ke_p95());
    worst_mean = std::max(worst_mean, ke());
  }
  // The packing itself must not creep: 99 % of the grains stay put; the largest displacement
  // (a rattler) is reported.
  std::vector<double> moved;
  for (std::size_t i = 0; i < x0.size(); ++i) moved.push_back(norm(sim.particles().x[i] - x0[i]));
  std::sort(moved.begin(), moved.end());
  const double p99 = moved[moved.size() * 99 / 100], median = moved[moved.size() / 2];
  WARN("settled after " << steps << " steps; holding: max KE of the 95th-percentile grain "
                        << worst_ke << " (mean per grain " << worst_mean << ")"
                        << ", displacement median " << median << ", 99th percentile " << p99
                        << ", largest " << moved.back() << " (a rattler on the base)"
                        << "; energy change over the hold at most " << rise);
  // At rest nothing may feed the bed: its mechanical energy only falls. (The 95th-percentile
  // grain's KE is no bound here: a spinning rattler may catch on a neighbour at any time and
  // hand its energy, 1e-4 m g D, to the bed, which then shakes at 1e-8 .. 1e-7 per grain for
  // a while as it dissipates it; seen after 66 000 steps of the hold.) E ~ 540 m g D, mostly
  // potential: 1e-8 is 2e-11 of it, far above the round-off of the sum (1e-13).
  CHECK(rise < 1e-8);
  // KE < 1e-8 m g D per grain allows speeds ~1.4e-4 sqrt(gD): over the 10 time units of the
  // hold, 1.4e-3 D. Creep would be a drift beyond that; the bulk must stay far below it.
  CHECK(median < 1e-5);
  CHECK(p99 < 1e-3);
}

TEST_CASE("a small channel at 50 deg with grains launched at up to 20 sqrt(gD) stays stable",
          "[dem][hard]") {
  const auto s = test::scene({"geometry.length=10", "geometry.width=10", "geometry.holdup=2.6",
                              "geometry.angle_deg=50", "run.threads=1", "initial.speed=0"});
  auto p = dem::make_initial_packing(s);
  REQUIRE(p.size() > 400);
  std::uint64_t state = 12345; // launch velocities: uniform directions, speeds up to 20
  auto u = [&] {
    state = state * 6364136223846793005ULL + 1442695040888963407ULL;
    return static_cast<double>(state >> 11) * 0x1.0p-53;
  };
  for (auto& v : p.v) {
    const double sp = 20.0 * u(), cz = 2 * u() - 1, ph = 2 * 3.141592653589793 * u();
    const double sz = std::sqrt(1 - cz * cz);
    v = {sp * sz * std::cos(ph), sp * sz * std::sin(ph), sp * cz};
  }
  dem::Simulation sim(s, dem::derive_contacts(s), p);
  const double e_start = sim.kinetic_translational();
  double max_overlap = 0, max_ke = 0;
  const auto steps = static_cast<std::uint64_t>(5.0 / sim.dt());
  for (std::uint64_t k = 0; k < steps; ++k) {
    dem::StepTally t;
    const bool measure = k % 10 == 0;
    sim.step(measure ? &t : nullptr);
    if (measure) {
      max_overlap = std::max(max_overlap, t.max_overlap);
      max_ke = std::max(max_ke, sim.kinetic_translational() + sim.kinetic_rotational());
    }
  }
  const auto& q = sim.particles();
  bool finite = true, inside = true;
  for (std::size_t i = 0; i < q.size(); ++i) {
    finite = finite && std::isfinite(q.x[i].x + q.x[i].y + q.x[i].z + norm(q.v[i]) + norm(q.w[i]));
    inside = inside && q.x[i].z > 0 && q.x[i].y > 0 && q.x[i].y < s.width;
  }
  // Energy bound: the launch energy plus what gravity can give over 5 time units of free fall.
  const double m = static_cast<double>(q.size());
  const double bound = e_start + m * 0.5 * std::pow(20.0 + 5.0, 2);
  WARN("largest overlap " << max_overlap << " D, largest kinetic energy " << max_ke << " (start "
                          << e_start << ")");
  CHECK(finite);
  CHECK(inside);
  CHECK(max_ke < bound);
  CHECK(max_overlap < 0.1);
}
