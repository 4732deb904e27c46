// The steady-state detector on synthetic series of known truth (criterion: run_steady.hpp).
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <random>

#include "chute/dem/run_steady.hpp"

using namespace chute::dem;

namespace {

// Portable normal deviates (Box-Muller on a 53-bit uniform): the same series everywhere.
struct Noise {
  std::mt19937_64 rng;
  explicit Noise(std::uint64_t seed) : rng(seed) {}
  double uniform() { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }
  double normal() {
    const double u1 = 1.0 - uniform(), u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * 3.141592653589793 * u2);
  }
};

struct Series {
  std::vector<double> t, v, e;
};

// Feeds the detector sample by sample, as the driver does; returns the first steady time or -1.
template <class V, class E>
double first_steady(V vfun, E efun, double dt, double t_max, const SteadyCriterion& c,
                    Series* out = nullptr) {
  Series s;
  for (double t = dt; t <= t_max + 1e-9; t += dt) {
    s.t.push_back(t);
    s.v.push_back(vfun(t));
    s.e.push_back(efun(t));
    if (steady_test(s.t, s.v, s.e, c).steady) {
      if (out) *out = s;
      return t;
    }
  }
  if (out) *out = s;
  return -1;
}

} // namespace

TEST_CASE("steady detector: an exponential approach with noise is detected once converged",
          "[dem][run][steady]") {
  const double tau = 20, v_inf = 10, e_inf = 50, sigma = 0.05;
  SteadyCriterion c;
  c.window = 100; // the documented requirement: window well above the relaxation time
  c.tolerance = 0.01;
  for (std::uint64_t seed : {1u, 2u, 3u, 4u, 5u}) {
    Noise nv(seed), ne(seed + 100);
    auto v = [&](double t) { return v_inf * (1 - std::exp(-t / tau)) + sigma * nv.normal(); };
    auto e = [&](double t) {
      return e_inf * (1 - std::exp(-t / (0.5 * tau))) + 5 * sigma * ne.normal();
    };
    Series s;
    const double ts = first_steady(v, e, 0.5, 2000, c, &s);
    INFO("seed " << seed << ", detected at t = " << ts);
    REQUIRE(ts > 0);
    // Not before the approach is done: at detection the remaining distance is far below tol,
    // and the mean over the detection window is within tol of the limit.
    CHECK(std::exp(-ts / tau) < c.tolerance);
    const auto verdict = steady_test(s.t, s.v, s.e, c);
    CHECK(std::abs(verdict.velocity.mean - v_inf) < c.tolerance * v_inf);
    CHECK(std::abs(verdict.energy.mean - e_inf) < c.tolerance * e_inf);
    // And not absurdly late: the drift of the halves falls below tol a few tau after W.
    CHECK(ts < c.window + 8 * tau);
  }
}

TEST_CASE("steady detector: a linear drift is never steady", "[dem][run][steady]") {
  SteadyCriterion c;
  c.window = 100;
  c.tolerance = 0.01;
  Noise n(7);
  // Drift between the half-window means: 0.01 * W/2 = 0.5, i.e. >= 2 % of V (<= 25) up to t = 2000.
  auto v = [&](double t) { return 5 + 0.01 * t + 0.05 * n.normal(); };
  auto e = [&](double) { return 50.0; };
  CHECK(first_steady(v, e, 0.5, 2000, c) < 0);
  // The energy drifting alone also keeps the run unsteady.
  auto v0 = [&](double) { return 10.0 + 0.05 * n.normal(); };
  auto e1 = [&](double t) { return 50 + 0.1 * t; };
  CHECK(first_steady(v0, e1, 0.5, 2000, c) < 0);
}

TEST_CASE("steady detector: noise too large to resolve the tolerance is not called steady",
          "[dem][run][steady]") {
  SteadyCriterion c;
  c.window = 100;
  c.tolerance = 0.01;
  Noise n(11);
  // 10 % white noise: each half mean has a standard error of ~1 %, so the criterion
  // d + 2 s <= tol |m| cannot pass, although the true mean does not drift.
  auto v = [&](double) { return 10 + 1.0 * n.normal(); };
  auto e = [&](double) { return 50.0; };
  CHECK(first_steady(v, e, 0.5, 1000, c) < 0);
  // The same noise with a window 100 times longer resolves it.
  SteadyCriterion wide = c;
  wide.window = 10000;
  Noise m(11);
  auto v2 = [&](double) { return 10 + 1.0 * m.normal(); };
  const double ts = first_steady(v2, e, 0.5, 12000, wide);
  CHECK(ts >= wide.window);
}

TEST_CASE("steady detector: flat series steady at the first full window; short series never",
          "[dem][run][steady]") {
  SteadyCriterion c;
  c.window = 10;
  c.tolerance = 0.01;
  Noise n(3);
  auto v = [&](double) { return 2 + 0.001 * n.normal(); };
  auto e = [&](double) { return 1.0; };
  CHECK_THAT(first_steady(v, e, 0.1, 100, c), Catch::Matchers::WithinAbs(10.1, 1e-6));
  // A stopped flow: V_L = E_k = 0 is steady through the absolute floors.
  auto zero = [](double) { return 0.0; };
  CHECK_THAT(first_steady(zero, zero, 0.1, 100, c), Catch::Matchers::WithinAbs(10.1, 1e-6));
  // Fewer samples than min_samples in a window: never.
  SteadyCriterion sparse = c;
  sparse.min_samples = 1000;
  CHECK(first_steady(v, e, 0.1, 100, sparse) < 0);
}

TEST_CASE("averaging window check: a slow drift after a plateau is refused, noise is not",
          "[dem][run][steady]") {
  // What the campaign's H = 6, 20 deg run did: a plateau at V_L = 13.37 the detector latched
  // on, then a decline of ~0.6 % per 10 time units over the 50-unit average.
  SteadyCriterion c;
  Noise noise(7);
  std::vector<double> t, v, flat;
  for (int k = 0; k <= 100; ++k) {
    const double tk = 330.0 + 0.5 * k;
    t.push_back(tk);
    const double n = 0.03 * noise.normal();
    v.push_back(13.37 - 0.006 * (tk - 330.0) + n);
    flat.push_back(13.37 + n);
  }
  CHECK(window_drifts(t, v, c));
  CHECK_FALSE(window_drifts(t, flat, c));
  // A drift within the tolerance (0.5 % across the window) is no reason to refuse.
  std::vector<double> slow;
  for (std::size_t k = 0; k < t.size(); ++k)
    slow.push_back(flat[k] * (1.0 + 1e-4 * (t[k] - 330.0)));
  CHECK_FALSE(window_drifts(t, slow, c));
  // A drift beyond the tolerance but hidden in noise ten times larger: not refused either.
  std::vector<double> noisy;
  for (std::size_t k = 0; k < t.size(); ++k)
    noisy.push_back(13.37 - 0.003 * (t[k] - 330.0) + 3.0 * noise.normal());
  CHECK_FALSE(window_drifts(t, noisy, c));
  // Too few samples: never refused.
  CHECK_FALSE(window_drifts({1, 2, 3}, {1, 2, 3}, c));
}
