// What streaming the engine's state costs on this machine, with next to no arithmetic: the
// floor under "flat throughput" (issue 5). A model step touches the arrays a serial step of the
// bench scene touches, in the engine's layout and order, per grain, in the engine's two passes:
// the force loop (its near-list slots, 8 B each, and touching flags, 1 B each, 4.2 per grain,
// of which 2.8 are read; the tangential springs of those entries, 24 B each, read and written;
// x, v, w read; F, T written), then the closing kick with the next step's opening kick and
// drift (v, w, F, T, x, the rebuild positions x0 and the single-precision near_at: read; v, w,
// x: written; Simulation::step's open steps). It prints the time per
// grain-step from 1e3 to 1e6 grains, next to which chute_bench's own figures can be read: what
// the engine loses between the two ends beyond this floor is its own. The last two columns
// time the same bytes in another layout (State<true>), as a lead for the engine.
//
//   chute_memory_stream [grains...]      (default 1e3 1e4 1e5 1e6)
#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <vector>

namespace {

struct Vec3 {
  double x, y, z;
};

constexpr double kEntries = 4.2;    // list entries per grain (default skin, dense bed)
constexpr std::size_t kNearPer = 3; // near-list entries per grain (2.8 in the bench bed)

// The engine's layout (Interleaved = false): one array per quantity, ten streams in the
// opening pass. Interleaved: x, v, w in one 72-byte record per grain and F, T in another, the
// same bytes in four streams fewer; a layout the engine does not have, measured as a lead.
template <bool Interleaved>
struct State {
  struct Kin {
    Vec3 x, v, w;
  };
  struct Load {
    Vec3 f, t;
  };
  std::vector<Vec3> x, v, w, f, t; // the engine's layout
  std::vector<Kin> kin;            // interleaved
  std::vector<Load> load;
  std::vector<Vec3> x0, h;
  std::vector<float> near_at;
  std::vector<std::uint64_t> near;
  std::vector<std::uint8_t> touching;
  explicit State(std::size_t n)
      : x0(n, {1, 2, 3}), h(std::size_t(kEntries * n) + 8, {0, 0, 0}), near_at(3 * n, 0.f),
        near(std::size_t(kEntries * n) + 8), touching(std::size_t(kEntries * n) + 8, 1) {
    if constexpr (Interleaved) {
      kin.assign(n, Kin{{1, 2, 3}, {1, 1, 1}, {1, 1, 1}});
      load.assign(n, Load{{0, 0, 1}, {0, 0, 0}});
    } else {
      x.assign(n, {1, 2, 3}), v.assign(n, {1, 1, 1}), w.assign(n, {1, 1, 1});
      f.assign(n, {0, 0, 1}), t.assign(n, {0, 0, 0});
    }
    // Slot k of grain i: the entries of a grain lie together, the near ones first.
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t k = 0; k < kNearPer; ++k) {
        const std::size_t e = std::size_t(kEntries * i) + k;
        near[e] = e | std::uint64_t(i > 0 ? i - 1 : 0) << 32;
      }
  }
  std::size_t size() const { return x0.size(); }
  Vec3& X(std::size_t i) { return Interleaved ? kin[i].x : x[i]; }
  Vec3& V(std::size_t i) { return Interleaved ? kin[i].v : v[i]; }
  Vec3& W(std::size_t i) { return Interleaved ? kin[i].w : w[i]; }
  Vec3& F(std::size_t i) { return Interleaved ? load[i].f : f[i]; }
  Vec3& T(std::size_t i) { return Interleaved ? load[i].t : t[i]; }
  double bytes_per_grain() const {
    const double n = double(size());
    return (6 * 24.0 * n + 12.0 * n + (24.0 + 8.0 + 1.0) * double(h.size())) / n;
  }
};

template <bool I>
double step(State<I>& s, double dt) {
  const std::size_t n = s.size();
  double sink = 0;
  for (std::size_t i = 0; i < n; ++i) { // the force loop's memory traffic
    const std::size_t e0 = std::size_t(kEntries * i);
    double a = s.X(i).x + s.V(i).y + s.W(i).z;
    for (std::size_t k = 0; k < kNearPer; ++k) {
      const std::uint64_t q = s.near[e0 + k];
      const std::size_t e = std::uint32_t(q), j = q >> 32;
      a += s.X(j).y * double(s.touching[e]);
      Vec3& h = s.h[e];
      h.x += dt * a, h.y += dt, h.z += dt * h.x;
    }
    s.F(i) = {a, 1.0, 2.0};
    s.T(i) = {a, 0.0, 1.0};
  }
  for (std::size_t i = 0; i < n; ++i) { // both kicks and the drift, and the bounds it gathers
    Vec3 &v = s.V(i), &w = s.W(i), &x = s.X(i);
    const Vec3 &f = s.F(i), &t = s.T(i);
    v.x += dt * f.x, v.y += dt * f.y, v.z += dt * f.z;
    w.x += dt * t.x, w.y += dt * t.y, w.z += dt * t.z;
    x.x += dt * v.x, x.y += dt * v.y, x.z += dt * v.z;
    sink = std::max(sink, x.x - s.x0[i].x - s.near_at[3 * i]);
  }
  return sink;
}

/// Best of 5 runs of ~2e7 grain-steps, in ns per grain-step; `bytes`: the state per grain.
template <bool I>
double time_model(std::size_t n, double* bytes = nullptr) {
  State<I> s(n);
  if (bytes) *bytes = s.bytes_per_grain();
  const std::size_t steps = std::max<std::size_t>(3, std::size_t(2e7 / double(n)));
  double best = 1e30, sink = 0;
  for (int rep = 0; rep < 5; ++rep) {
    const auto t0 = std::chrono::steady_clock::now();
    for (std::size_t k = 0; k < steps; ++k) sink += step(s, 1e-9);
    const double sec = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    best = std::min(best, sec / double(steps * n) * 1e9);
  }
  if (sink == 12345.0) std::printf(" "); // keeps the sums alive
  return best;
}

} // namespace

int main(int argc, char** argv) {
  std::vector<std::size_t> sizes;
  for (int a = 1; a < argc; ++a) sizes.push_back(std::size_t(std::atof(argv[a])));
  if (sizes.empty()) sizes = {1000, 10000, 100000, 1000000};
  std::printf(
      "| grains | state B/grain | ns per grain-step (best of 5) | vs smallest | interleaved "
      "x, v, w and F, T: ns | vs smallest |\n");
  std::printf("|---|---|---|---|---|---|\n");
  double first = 0, first_i = 0;
  for (const std::size_t n : sizes) {
    double bytes = 0; // the same in both layouts
    const double t = time_model<false>(n, &bytes), ti = time_model<true>(n);
    if (first == 0) first = t, first_i = ti;
    std::printf("| %zu | %.0f | %.2f | %.2f | %.2f | %.2f |\n", n, bytes, t, first / t, ti,
                first_i / ti);
  }
  return 0;
}
