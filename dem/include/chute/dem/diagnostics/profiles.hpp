#pragma once
// Profiles (paper, sec. 4, Figs. packing_velocity and temp).
//   phi_z(z): volume fraction averaged over y, from EXACT sphere-slab volumes in slabs of
//             field_dz (kernel-free, so it resolves layering and int phi_z dz = H exactly when
//             the grid covers the flow).
//   phi_y(y): depth-integrated volume fraction int phi dz [D] in slabs of field_dy (exact
//             slabs too); its mean over y is H.
//   vx_z, T_z: rho-weighted y-averages of the coarse-grained fields, sum_y rho v_x / sum_y rho
//             and sum_y rho T / sum_y rho (T is the LOCAL temperature, so the mean shear across
//             y is not counted as agitation). vx_y, T_y: the same, depth-averaged over z.
#include <vector>

#include "chute/dem/diagnostics/coarse_graining.hpp"

namespace chute::dem::diag {

/// Adds one sample's exact slab volumes to vol_z (n_z cells) and vol_y (n_y cells); either
/// may be null.
void add_slab_volumes(const Grid& g, const Particles& p, double* vol_z, double* vol_y);

struct Profiles {
  std::vector<double> y, phi_y, vx_y, T_y, z, phi_z, vx_z, T_z;
};

/// `vol_z`, `vol_y`: sums of add_slab_volumes over `samples` samples; `f`: cross_section().
Profiles make_profiles(const Grid& g, const CrossSection& f, const std::vector<double>& vol_z,
                       const std::vector<double>& vol_y, std::size_t samples);

/// phi_z from summed slab volumes (as in make_profiles).
std::vector<double> phi_z_from_volumes(const Grid& g, const std::vector<double>& vol_z,
                                       std::size_t samples);

} // namespace chute::dem::diag
