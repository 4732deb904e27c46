#pragma once
// Local rheology from the DEM's coarse-grained cross-section fields (issue 23; definitions in
// docs/calibration.md, "Local rheology"). Per cell: the strain rate of the x-averaged velocity,
// the pressure and shear stress, mu = tau/p, the inertial number I, and the angle between the
// principal axes of the stress and strain-rate deviators. Over the dense cells of several runs:
// the fits of mu(I) = mu_s + (mu_2 - mu_s)/(1 + I0/I) (GDR MiDi 2004; Jop, Forterre & Pouliquen
// 2006) and phi(I) = phi_max - b I, and how well the fitted law holds per region.
#include <array>
#include <cstddef>
#include <numbers>
#include <string>
#include <vector>

#include "chute/calibration/data.hpp"
#include "chute/calibration/nlinear_fit.hpp"
#include "chute/runfile/fields.hpp"

namespace chute::calibration {

/// The transverse model's default constants (continuum Rheology; Jop et al. 2006, glass beads),
/// printed next to the fit.
namespace jop2006 {
inline constexpr double mu_s = 0.38, mu_2 = 0.64, i0 = 0.279;
}

/// Grain material density in the project's units (D = 1, m = 1: rho_s = m / (pi D^3 / 6)).
inline constexpr double kGrainDensity = 6.0 / std::numbers::pi;

/// A symmetric 3x3 tensor by its components xx, xy, xz, yy, yz, zz.
using Sym3 = std::array<double, 6>;

/// The local state of one cell. NaN where undefined (no pressure, no shear, degenerate axes).
struct CellInvariants {
  double p = 0.0;          ///< tr(sigma)/3, compression positive
  double tau = 0.0;        ///< sqrt(sigma':sigma' / 2)
  double shear_rate = 0.0; ///< sqrt(2 D':D')
  double mu = 0.0;         ///< tau / p
  double inertial = 0.0;   ///< I = shear_rate d / sqrt(p / rho_s)
  double misalignment_deg = 0.0;
};

/// Invariants of a cell's stress (compression positive) and strain rate.
CellInvariants cell_invariants(const Sym3& stress, const Sym3& strain_rate,
                               double grain_diameter = 1.0, double rho_s = kGrainDensity);

/// Angle [deg, 0..90] between the major compressive axis of the stress deviator (its largest
/// eigenvalue: stress is compression positive) and that of the strain-rate deviator (its
/// smallest eigenvalue), from Eigen's SelfAdjointEigenSolver. Coaxial (sigma' = -2 eta D')
/// gives 0. NaN when either axis is not defined (a repeated eigenvalue, a zero tensor).
double misalignment_deg(const Sym3& stress, const Sym3& strain_rate);

/// The strain-rate tensor of the x-averaged velocity (d/dx = 0) in every cell, row-major
/// [z][y]: D_xy = dvx/dy / 2, D_xz = dvx/dz / 2, D_yy = dvy/dy, D_zz = dvz/dz,
/// D_yz = (dvy/dz + dvz/dy) / 2, D_xx = 0. Central differences; one-sided where a neighbour is
/// off the grid or has no grains (NaN velocity); y wraps when periodic. NaN where a derivative
/// has no finite neighbour. Needs maps vx, vy, vz.
std::vector<Sym3> strain_rate_field(const runfile::CrossSectionFields& f);

/// The symmetric part of the stress in every cell (stress_xy and stress_yx averaged when both
/// are present; the contact stress of frictional grains is not symmetric). Needs stress_xx,
/// stress_yy, stress_zz, stress_xy, stress_xz, stress_yz; uses stress_yx, stress_zx, stress_zy
/// when present.
std::vector<Sym3> stress_field(const runfile::CrossSectionFields& f);

/// The maps the measurement needs, and the transposed shear stresses it uses when present.
const std::vector<std::string>& rheology_required_maps();
const std::vector<std::string>& rheology_optional_maps();

enum class Region { base, walls, core, dilute };
std::string to_string(Region r);

struct RheologyOptions {
  double phi_min = 0.3;             ///< dense: phi >= phi_min
  double i_min = 1e-3, i_max = 1.0; ///< fitted I range
  std::size_t margin_cells = 2;     ///< cells left out next to each side wall and the base
  double base_layer = 3.0;          ///< region "base": z < base_layer [D]
  double wall_layer = 3.0;          ///< region "walls": y < wall_layer or y > W - wall_layer
  double grain_diameter = 1.0;      ///< d in I
  double rho_s = kGrainDensity;     ///< grain material density in I
  FitOptions fit;
};

/// One cell with grains (phi > 0).
struct RheologyCell {
  std::size_t run = 0;
  double y = 0.0, z = 0.0, phi = 0.0;
  CellInvariants inv;
  Region region = Region::core;
  bool valid = false;    ///< dense, p > 0, shear rate > 0, finite I and mu
  bool selected = false; ///< valid, away from the walls and base by margin_cells, I in range
};

/// Why the cells with grains were not fitted (one reason per cell, the first that applies).
struct SelectionCounts {
  std::size_t with_grains = 0, dilute = 0, no_pressure = 0, no_shear = 0, margin = 0,
              outside_range = 0, selected = 0;
};

/// The cells of one run's fields (maps of rheology_required_maps() plus phi).
std::vector<RheologyCell> rheology_cells(const runfile::CrossSectionFields& f,
                                         const RheologyOptions& o, std::size_t run,
                                         SelectionCounts& counts);

/// How well the fitted mu(I) holds in one region (all valid cells of the region, fitted or not).
struct RegionStats {
  Region region = Region::core;
  std::size_t cells = 0;     ///< valid cells (dilute: cells with 0 < phi < phi_min)
  std::size_t selected = 0;  ///< of them in the fit
  double rms_relative = 0.0; ///< RMS of (mu - mu_fit(I)) / mu_fit(I)
  double median_misalignment_deg = 0.0;
  double median_inertial = 0.0;
};

struct RheologyResult {
  FitResult mu_fit;                 ///< mu_s, mu_2, i0
  FitResult phi_fit;                ///< phi_max, b
  std::vector<RegionStats> regions; ///< base, walls (none when periodic), core, dilute
  SelectionCounts counts;
  std::vector<std::string> runs;     ///< used
  std::vector<SkippedInput> skipped; ///< not used, with the reason
  std::vector<std::string> unsteady_included;
  /// Why [rheology] cannot be written (fit unusable, or values the transverse model refuses).
  std::vector<std::string> problems;
  bool writable() const { return problems.empty(); }
};

/// The run files' fields: steady runs (or finished ones with include_unsteady) holding every
/// map of rheology_required_maps(); the others are listed in `skipped` with the reason.
/// InputError for unreadable, damaged or misshapen input, and when no run is usable.
struct RheologyInputs {
  std::vector<runfile::CrossSectionFields> fields;
  std::vector<SkippedInput> skipped;
  std::vector<std::string> unsteady_included;
};
RheologyInputs read_rheology_inputs(const std::vector<std::string>& paths, bool include_unsteady);

/// Fits mu(I) (GSL, NlinearFit, internal ln I0) and phi(I) (fit_line) over the selected cells of
/// all runs and tabulates the regions. InputError when fewer than 4 cells are selected.
RheologyResult fit_rheology(const std::vector<runfile::CrossSectionFields>& runs,
                            const RheologyOptions& o);

/// The mu(I) fit alone, on (I, mu) points with unit weights (the covariance is scaled by
/// chi2/dof, i.e. set by the scatter). Not identifiable when the points span less than 10 % of
/// the transition s = I/(I + I0).
FitResult fit_mu_of_i(const std::vector<double>& inertial, const std::vector<double>& mu,
                      const FitOptions& options = {});

} // namespace chute::calibration
