#pragma once
// Secondary flows in the cross-section (paper, sec. 5, Figs. vort_map and vorticity).
//
// Omega_x = dv_z/dy - dv_y/dz of the averaged velocity. The velocity is first smoothed at the
// grain scale (box_smooth of rho and of the momentum density, then V = j_s / rho_s: mass
// weighted, so a solid-body rotation stays exact), and the derivatives are central differences
// over +-D/2 (one cell when the cell is wider than D/2). The "maximum inside the rolls" is the
// largest |Omega_x| over cells at least 1.5 D from the base and the side walls whose smoothed
// phi >= 0.02 (the wall layers' slip shear and the empty space above the flow are excluded).
//
// The rolls are located with the stream function of the mean in-plane mass flux,
// psi(y, z) = int_0^z rho v_y dz' (mass conservation makes it single valued; psi = 0 on the
// base). In each half channel the extremum of psi at z >= 1 D is the roll centre; R- (downward
// at the centre, the paper's only sense) has psi < 0 in the half y < W/2 and psi > 0 in the other.
#include <limits>
#include <vector>

#include "chute/dem/diagnostics/coarse_graining.hpp"

namespace chute::dem::diag {

struct RollAnalysis {
  std::vector<double> vorticity;      ///< Omega_x per cell (NaN where undefined)
  std::vector<double> streamfunction; ///< psi at the top edge of each cell [m / (D T)]
  double max_vorticity = std::numeric_limits<double>::quiet_NaN();
  /// Mean distance of the two roll centres from their nearest side wall (NaN: periodic / none).
  double roll_centre_distance = std::numeric_limits<double>::quiet_NaN();
  int roll_sense = 0;       ///< -1: R- (down at the centre), +1: up at the centre, 0: not a pair
  double roll_strength = 0; ///< max |psi|
};

/// From averaged densities (per cell, as in CrossSection): rho, j_y = rho v_y, j_z, phi.
RollAnalysis analyse_rolls(const Grid& g, const std::vector<double>& rho,
                           const std::vector<double>& jy, const std::vector<double>& jz,
                           const std::vector<double>& phi);

/// The roll pair from r.streamfunction alone (sets roll_centre_distance, roll_sense,
/// roll_strength): the last step of analyse_rolls, also run on a stored stream function when a
/// finished run is classified again (`chute dem export`).
void locate_rolls(const Grid& g, RollAnalysis& r);

} // namespace chute::dem::diag
