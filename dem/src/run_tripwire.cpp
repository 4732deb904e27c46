// Tripwires (see chute/dem/run_tripwire.hpp), and what a trip does to the run: a checkpoint of
// the state it tripped in, then the error.
#include "chute/dem/run_tripwire.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "chute/common/error.hpp"
#include "run_driver.hpp"

namespace chute::dem {
namespace {

// Classifies grain i; 0 = fine. Comparisons are written so that NaN fails them.
int classify(const Vec3& x, const Vec3& v, const Vec3& w, double W, bool walls,
             double vmax2) noexcept {
  const double s = x.x + x.y + x.z + v.x + v.y + v.z + w.x + w.y + w.z;
  if (!std::isfinite(s)) return 1;
  if (!(x.z >= 0.0)) return 2;
  if (walls && !(x.y >= 0.0 && x.y <= W)) return 2;
  if (!(norm2(v) <= vmax2)) return 3;
  return 0;
}

} // namespace

Trip check_grains(const Simulation& sim) noexcept {
  const Particles& p = sim.particles();
  const Scene& sc = sim.scene();
  const double W = sc.width, vmax2 = sc.max_speed * sc.max_speed;
  const bool walls = sc.has_side_walls();
  const std::size_t n = p.size();
  std::size_t bad = 0;
#pragma omp parallel for reduction(+ : bad) num_threads(sim.threads()) schedule(static)
  for (std::size_t i = 0; i < n; ++i) bad += classify(p.x[i], p.v[i], p.w[i], W, walls, vmax2) != 0;
  Trip t;
  if (bad == 0) return t;
  // Rare path: find the most serious kind present and list its grains.
  try {
    int worst = 3;
    for (std::size_t i = 0; i < n; ++i) {
      const int c = classify(p.x[i], p.v[i], p.w[i], W, walls, vmax2);
      if (c) worst = std::min(worst, c);
    }
    for (std::size_t i = 0; i < n; ++i)
      if (classify(p.x[i], p.v[i], p.w[i], W, walls, vmax2) == worst) {
        if (t.grains.size() < kMaxListed) t.grains.push_back(i);
        ++t.count;
      }
    t.tripped = true;
    std::ostringstream os;
    os.precision(6);
    const std::size_t g = t.grains.front();
    os << t.count << " grain(s) ";
    switch (worst) {
    case 1:
      t.reason = "nan";
      os << "with a non-finite position or velocity (NaN/inf), e.g. grain id " << p.id[g];
      break;
    case 2:
      t.reason = "behind_wall";
      os << "behind the base (z < 0)" << (walls ? " or a side wall (y < 0 or y > W = " : "")
         << (walls ? std::to_string(W) + ")" : "") << ", e.g. grain id " << p.id[g] << " at ("
         << p.x[g].x << ", " << p.x[g].y << ", " << p.x[g].z << ")";
      break;
    default:
      t.reason = "speed";
      os << "faster than limits.max_speed = " << sc.max_speed << ", e.g. grain id " << p.id[g]
         << " at speed " << norm(p.v[g]);
      break;
    }
    t.message = os.str();
  } catch (...) { // allocation failure while reporting: still trip
    t.tripped = true;
    t.reason = "nan";
    t.message = "a grain left the allowed state";
  }
  return t;
}

Trip check_overlap(const Simulation& sim, const StepTally& tally) {
  Trip t;
  const Scene& sc = sim.scene();
  if (tally.max_overlap <= sc.max_overlap) return t;
  t.tripped = true;
  t.reason = "overlap";
  // List the grains in offending contacts (pairs from the Verlet list, and walls).
  const Particles& p = sim.particles();
  const NeighbourList& nl = sim.neighbour_list();
  const Periodicity box = sim.box();
  std::vector<char> mark(p.size(), 0);
  for (std::size_t i = 0; i + 1 < nl.offsets.size() && i < p.size(); ++i) {
    for (std::uint32_t e = nl.offsets[i]; e < nl.offsets[i + 1]; ++e) {
      const PairEntry& en = nl.entries[e];
      const Vec3 xj{p.x[en.j].x + en.sx * box.length, p.x[en.j].y + en.sy * box.width, p.x[en.j].z};
      const double delta = p.r[i] + p.r[en.j] - norm(p.x[i] - xj);
      if (delta > sc.max_overlap) mark[i] = mark[en.j] = 1;
    }
    double dw = p.r[i] - p.x[i].z;
    if (sc.has_side_walls())
      dw = std::max({dw, p.r[i] - p.x[i].y, p.r[i] - (box.width - p.x[i].y)});
    if (dw > sc.max_overlap) mark[i] = 1;
  }
  for (std::size_t i = 0; i < p.size(); ++i)
    if (mark[i]) {
      if (t.grains.size() < kMaxListed) t.grains.push_back(i);
      ++t.count;
    }
  std::ostringstream os;
  os.precision(6);
  os << "overlap " << tally.max_overlap << " D exceeds limits.max_overlap = " << sc.max_overlap
     << " (" << t.count << " grain(s) involved"
     << (t.grains.empty() ? std::string()
                          : ", e.g. grain id " + std::to_string(p.id[t.grains.front()]))
     << "); the time step is too large for the impact speeds, or the stiffness too low";
  t.message = os.str();
  return t;
}

namespace driver {

void Driver::trip(const Trip& t) {
  pending_.push_back(snapshot());
  out_.state = "tripped";
  commit("tripped", false, &t);
  std::ostringstream os;
  os << "tripwire (" << t.reason << ") at t = " << sim_->time() << ", step " << sim_->step_count()
     << ": " << t.message << ". The state at the trip is checkpointed in " << path_
     << " (state \"tripped\"; /tripwire lists the grains)";
  throw RunError(os.str());
}

} // namespace driver
} // namespace chute::dem
