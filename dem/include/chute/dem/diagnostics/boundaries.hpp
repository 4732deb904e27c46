#pragma once
// Boundary diagnostics (paper, sec. 6).
//
// Forces: StepTally::wall_force is the force exerted BY the grains ON each wall. The normal
// loads are sign-corrected so they are positive: N_b = -F_b,z (the base is pushed to -z),
// N_w = -F_lo,y + F_hi,y (the wall y = 0 is pushed to -y, the wall y = W to +y).
//   mu_b = <F_b,x> / <N_b>,  mu_w = <F_lo,x + F_hi,x> / <N_w>,  lambda = <N_w> / (M g cos th)
//   tangential variants: |F_t| instead of F_x (base: |(F_x, F_y)|; each wall: |(F_x, F_z)|).
// Exact steady balance: the x-momentum of all grains gives M g sin th = <F_b,x> + <F_w,x>, so
//   tan th - mu_b - mu_w lambda = (<N_b> - M g cos th) / (M g cos th) * mu_b   (in steady state):
// it is zero when the walls carry no net weight (<N_b> = M g cos th, z-momentum with no mean
// wall friction along z). We report balance_residual = tan th - mu_b - mu_w lambda (the
// paper's check), and its two parts: momentum_residual = (M g sin th - <F_b,x> - <F_w,x>) /
// (M g cos th) (zero in ANY steady state) and basal_load = <N_b> / (M g cos th) (one when the
// walls carry no weight).
//
// Grains "touching" a wall: centre within r + 0.1 D of it (kTouchTolerance; in a dense layer
// that is the first layer, in a dilute one the grains within a tenth of a diameter of impact).
//   V_b, V_w: mean v_x of touching grains (both walls pooled), ratio of per-sample sums.
//   omega_b: mean rolling spin (omega x n)_x (= omega_y at the base): omega_b D/2 = V_b when
//            the grains roll without sliding; omega_w likewise.
//   g_b = |<v - (D/2) omega x n>| (paper sec. 6), n the unit normal into the flow; g_w alike.
//   T_b, T_w: (1/3) <|v - <v>_bin|^2> of the touching grains, the mean taken per bin of ~1 D
//            along the wall (y for the base, z for the side walls), so the mean shear along the
//            wall is not counted as agitation.
//   Fr_b = V_b / sqrt(g H cos th), Fr_w = V_w / sqrt(g H cos th), H = N (pi/6) / (L W).
#include <array>

#include "chute/dem/diagnostics/estimators.hpp"

namespace chute::dem::diag {

inline constexpr double kTouchTolerance = 0.1;

/// Number of ~1 D bins along the base (y) and along the side walls (z).
std::size_t base_bins(const Grid& g) noexcept;
std::size_t wall_bins(const Grid& g) noexcept;

/// The sum of -force over the wall contacts of `records` (what the tally measures).
std::array<Vec3, 3> wall_forces_from_records(const std::vector<ContactRecord>& records);

/// Appends one sample to the boundary series and adds the touching grains' per-bin sums
/// (keys bb_* and bw_*) to every Sums given.
void add_boundary_sample(const Grid& g, const Particles& p, const StepTally& tally, Series& series,
                         const std::vector<Sums*>& bins);

struct BoundaryContext {
  double mass = 0;     ///< M, total grain mass
  double holdup = 0;   ///< H = N V / (L W)
  double angle = 0;    ///< theta [rad]
  bool side_walls = true;
};

/// Fills the boundary scalars (mu_b, mu_w, ..., balance_residual) into `out`.
void boundary_scalars(const BoundaryContext& ctx, const Series& series, const Sums& total,
                      std::size_t samples, const std::vector<Block>& blocks,
                      std::map<std::string, runfile::Scalar>& out);

/// T of touching grains from per-bin sums with prefix "bb" or "bw" (NaN when none touched).
double touching_temperature(const Sums& s, const char* prefix);

} // namespace chute::dem::diag
