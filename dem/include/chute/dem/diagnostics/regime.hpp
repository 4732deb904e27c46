#pragma once
// The flow regime of a steady run: U, SR, R-, C, AC (paper, secs. 3 and 5). The paper names
// the regimes from maps and figures; the thresholds below are OUR reading of it, documented so
// the classification can be argued with (and changed in one place):
//  1. not steady (run not steady)                         -> "not steady"
//     arrested: steady with |V_L| < 1e-3 sqrt(gD) (below the flowing threshold the bed
//     decelerates and stops; the steady-state detector's V_L floor is the same 1e-3)
//                                                         -> "arrested"
//  2. supported: a dense core above a dilute basal layer. On the grain-scale smoothed phi map:
//     phi_max >= 0.3, the core (position of phi_max) at z* >= 2 D, and the basal layer under
//     it (smoothed phi of the row centred nearest z = D/2 at y*) phi_base <= 0.5 phi_max.
//       C  if std(S) < 0.05 and |<S>| < 0.05 (symmetric core),
//       AC otherwise (the paper: S "becomes significant" with the rocking core at >= 30 deg).
//  3. dense (not supported):
//       U  if max|Omega_x| < 0.1 sqrt(g/D) (the paper: "less than 1e-1" for U),
//       else rolls: SR if the flow is still layered (layering index I_L >= 0.25; the paper's SR
//       is "a dense and layered flow regime with two small longitudinal vortices") and the roll
//       centres (stream-function extrema) lie within W/6 of the side walls; otherwise R- with
//       downward flow at the centre, "R+" if upward (never seen in the paper; reported honestly
//       rather than forced into R-). Without the layering condition an unlayered bed with one
//       full-width roll pair whose centres sit near W/6 read as SR (our H = 4, 25 deg run).
// Beyond that the layering index marks no transition: the paper notes it falls progressively
// over U -> R- -> supported.
#include <limits>
#include <string>
#include <vector>

#include "chute/dem/diagnostics/coarse_graining.hpp"

namespace chute::dem::diag {

struct RegimeCriteria {
  double supported_phi_max = 0.3;
  double supported_core_height = 2.0;
  double supported_base_ratio = 0.5;
  double asymmetric_skewness = 0.05;
  double roll_vorticity = 0.1;
  double side_roll_fraction = 1.0 / 6.0;
  double side_roll_layering = 0.25;
  double arrest_velocity = 1e-3; ///< |V_L| below this [sqrt(gD)]: "arrested"
};

/// The dense core on the smoothed phi map.
struct Core {
  double phi_max = 0, y = 0, z = 0, phi_base = 0;
};
Core find_core(const Grid& g, const std::vector<double>& phi_smoothed);

struct RegimeInputs {
  bool steady = false;
  Core core;
  double max_vorticity = 0;
  double roll_centre_distance = 0; ///< NaN when periodic in y
  int roll_sense = 0;
  double skewness_std = 0, skewness_mean = 0; ///< NaN when periodic in y
  double layering_index = 0;
  double width = 0;
  double v_l = std::numeric_limits<double>::quiet_NaN(); ///< V_L; NaN: not known (not arrested)
};

std::string classify_regime(const RegimeInputs& in, const RegimeCriteria& c = {});

} // namespace chute::dem::diag
