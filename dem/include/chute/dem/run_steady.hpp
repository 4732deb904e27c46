#pragma once
// Steady-state detector of a chute run, on the V_L(t) and kinetic-energy E_k(t) series.
//
// Criterion (run.steady_window = W, run.steady_tolerance = tol): take the samples of the last
// W time units, split them into an early and a late half, and average each half with its
// block-average standard error (statistics.hpp, Flyvbjerg & Petersen 1989). The drift of a
// series is d = |m_late - m_early|; its noise is s = sqrt(se_early^2 + se_late^2). The series is
// steady when the drift, enlarged by two standard errors, stays within the tolerance:
//
//     d + 2 s <= tol * max(|m|, floor),        m = mean over the whole window,
//
// i.e. the drift is below the tolerance at ~95 % confidence, not merely hidden by noise (a noisy
// series is declared steady only once the window holds enough samples to resolve the
// tolerance). `floor` keeps the relative criterion meaningful for a flow that stops (V_L -> 0).
// The run is steady when V_L and E_k both pass; the detector is evaluated after every series
// sample and latches at the first pass (steady_since = the time of that sample, the end of the
// first window without drift).
//
// A drift detector only sees relaxation faster than its window: an exponential approach with
// time constant tau drifts by ~ (1 - e^{-W/2tau}) of its remaining distance per half window,
// so W should exceed the flow's relaxation time (the paper's flows: ~ 100-300 time units).
#include <cstddef>
#include <vector>

namespace chute::dem {

struct SteadyCriterion {
  double window = 100.0;        ///< W [time]
  double tolerance = 0.01;      ///< tol (relative)
  double confidence = 2.0;      ///< standard errors added to the drift
  std::size_t min_samples = 16; ///< per window; fewer: never steady
};

struct DriftResult {
  bool steady = false;
  double mean = 0, drift = 0, noise = 0, scale = 0; ///< m, d, s, max(|m|, floor)
  std::size_t samples = 0;
};

/// Applies the criterion to the samples (t_k, y_k) with t_k >= t_end - W (t_end = last time).
/// `t` must be increasing and the series must span at least W, else not steady.
DriftResult drift_test(const std::vector<double>& t, const std::vector<double>& y,
                       const SteadyCriterion& c, double floor);

/// Both series (V_L and E_k per grain, floors 1e-3 sqrt(gD) and 1e-6 m g D) at once.
struct SteadyVerdict {
  bool steady = false;
  DriftResult velocity, energy;
};
SteadyVerdict steady_test(const std::vector<double>& t, const std::vector<double>& v_l,
                          const std::vector<double>& e_k_per_grain, const SteadyCriterion& c);

/// The averaging window checked after the fact: V_L's samples (t_k, v_k) over the whole window,
/// split in halves as above. True when the drift exceeds the tolerance AND is significant
/// (d > tol max(|m|, 1e-3) and d > confidence s): a plateau the detector latched on ended in a
/// slow drift (a second, slower relaxation), so the window is no steady average. Noise alone
/// (d ~ s) never rejects a window.
bool window_drifts(const std::vector<double>& t, const std::vector<double>& v_l,
                   const SteadyCriterion& c);

} // namespace chute::dem
