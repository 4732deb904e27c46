#pragma once
/// @file
/// @brief The lumped model in time: V_L(t) from rest, against the DEM's spin-up
/// (docs/continuum.md, "Spin-up").
#include <vector>

#include "chute/continuum/lumped.hpp"

namespace chute::continuum {

/// V_L(t) of eq. (1) of lumped.hpp from rest to its steady state V*.
struct SpinUp {
  Status status = Status::steady;
  double v_steady = kNaN;
  std::vector<double> fractions, t_reach; ///< first time V_L = f V* (CVODE root finding)
  std::vector<double> t, v;               ///< V_L at the requested sample times
};

/// Integrates from V = 0 with CVODE (BDF, analytic Jacobian), root functions V - f V* for each
/// fraction f in (0, 1), and samples V at `sample_times` (increasing, >= 0) up to the last root
/// or the last sample time, whichever is later. A scene that is not steady (arrested, runaway)
/// returns that status and no times.
SpinUp spin_up(const LumpedModel& model, const LumpedOptions& opt,
               const std::vector<double>& fractions, const std::vector<double>& sample_times = {});

/// The first time a sampled series (t, v) reaches `level` (linear interpolation between the
/// bracketing samples); NaN if it never does.
double first_crossing(const std::vector<double>& t, const std::vector<double>& v, double level);

} // namespace chute::continuum
