#pragma once
// Coarse graining on the (y, z) cross-section, averaged along the periodic x and over samples
// (Weinhart, Thornton, Luding & Bokhove, Granular Matter 14, 289 (2012); MercuryCG "YZ").
//
// Kernel: a Gaussian of width w cut off at c = cg_cutoff * w and renormalised on [-c, c], or
// plain bins. Field values are CELL AVERAGES of the coarse-grained field: the kernel is
// integrated over each cell (erf differences), so the grid sums conserve mass exactly for any
// w / cell size and w -> 0 is plain binning. The part of a kernel beyond a wall (base z = 0,
// side walls y = 0, W) is mirrored back into the domain (image kernel), so nothing leaks; in
// periodic y it wraps; above field_zmax it is lost (open top).
//
// Fields (sums over grains i and contacts c; K is the cell-averaged kernel, V_i = pi D^3/6):
//   phi = sum V_i K / L,  rho = sum m_i K / L,  j = sum m_i v_i K / L,  k = sum m_i v_i v_i K / L
//   V = j / rho,  T_ab = k_ab / rho - V_a V_b (mass-weighted <u_a u_b> - <u_a><u_b>, paper sec. 4)
//   sigma^k = rho T,  sigma^c_ab = sum_c f_a l_b psi_c / L (compression positive), where f is the
//   force on grain i, l = x_i - x_j (x_j: image centre of j, or the contact point on a wall)
//   and psi_c the line integral of K along the branch from x_j to x_i (Weinhart eq. for the
//   contact stress; wall contacts run to the contact point so the wall's share is included).
#include <array>
#include <map>
#include <string>
#include <vector>

#include "chute/dem/particles.hpp"
#include "chute/dem/scene.hpp"
#include "chute/dem/simulation.hpp"

namespace chute::dem::diag {

/// What lies beyond an end of an axis: a wall (kernel mirrored), a period, or nothing (lost).
enum class Edge { Mirror, Periodic, Open };

/// Uniform cells [j h, (j + 1) h), j = 0 .. n - 1.
struct Axis {
  std::size_t n = 1;
  double h = 1.0;
  Edge lo = Edge::Mirror, hi = Edge::Mirror;
  double centre(std::size_t j) const noexcept { return (static_cast<double>(j) + 0.5) * h; }
  double extent() const noexcept { return static_cast<double>(n) * h; }
  /// Maps an unbounded cell index onto the grid (mirror / wrap); -1 beyond an open edge.
  long fold(long j) const noexcept;
};

struct Weight {
  long index; ///< folded cell index
  double w;
};

/// The cell-averaged kernel along one axis.
class Kernel1D {
public:
  Kernel1D() = default;
  Kernel1D(bool gaussian, double width, double cutoff_in_widths);
  /// Appends the weights (summing to 1 before anything is lost at an open edge) of a unit
  /// mass at position p.
  void weights(const Axis& a, double p, std::vector<Weight>& out) const;
  bool gaussian() const noexcept { return gaussian_; }
  double width() const noexcept { return w_; }
  double support() const noexcept { return gaussian_ ? c_ : 0.0; }

private:
  double cdf(double u) const noexcept; // erf(u / (sqrt2 w)) for u clamped to [-c, c]
  bool gaussian_ = false;
  double w_ = 0.0, c_ = 0.0, norm_ = 1.0;
};

/// Fractions of a sphere's volume (radius r, centre p) in each cell: exact slab volumes
/// pi (r^2 u - u^3/3), kernel-free (used for the phi(z), phi(y) profiles and S(t)).
void sphere_slab_weights(const Axis& a, double p, double r, std::vector<Weight>& out);

/// The (y, z) grid of a scene: n_y = round(W / field_dy) cells of W / n_y (walls or period on
/// cell edges), n_z = ceil(field_zmax / field_dz) cells of field_dz from the base.
struct Grid {
  Axis y, z;
  double length = 1.0; ///< L, the x-average
  double width = 1.0;  ///< W
  bool periodic_y = false;
  std::size_t cells() const noexcept { return y.n * z.n; }
  std::size_t cell(std::size_t jy, std::size_t kz) const noexcept { return kz * y.n + jy; }
};
Grid make_grid(const Scene& scene);

/// Named sums over samples (flat arrays, cell index kz * n_y + jy). One type for the window
/// totals and the blocks, so checkpoints, merges and jackknife subtractions are generic.
using Sums = std::map<std::string, std::vector<double>>;

/// Where one sample's grain sums go (null: not wanted).
struct CgTargets {
  double* vol = nullptr;
  double* mass = nullptr;
  std::array<double*, 3> j{};
  std::array<double*, 6> k{}; ///< xx, xy, xz, yy, yz, zz
};

class CoarseGrainer {
public:
  CoarseGrainer() = default;
  CoarseGrainer(const Grid& grid, const Kernel1D& kernel) : grid_(grid), kernel_(kernel) {}
  /// Adds one sample of grain sums to every target set given.
  void add_particles(const Particles& p, const std::vector<CgTargets>& targets) const;
  /// Adds one sample of contact-stress sums f_a l_b psi (stress[3 a + b]).
  void add_contacts(const std::vector<ContactRecord>& records,
                    const std::array<double*, 9>& stress) const;
  /// The line-integral weights of the branch from (y0, z0) to (y1, z1) (sum 1), as cells.
  void branch_weights(double y0, double z0, double y1, double z1, std::vector<Weight>& out) const;
  const Grid& grid() const noexcept { return grid_; }
  const Kernel1D& kernel() const noexcept { return kernel_; }

private:
  Grid grid_;
  Kernel1D kernel_;
};

/// Averaged cross-section fields from the window sums (NaN where rho = 0).
struct CrossSection {
  std::vector<double> phi, rho, vx, vy, vz;
  std::array<std::vector<double>, 6> T; ///< xx, xy, xz, yy, yz, zz
  std::vector<double> Ttr;              ///< T = tr / 3
  std::array<std::vector<double>, 9> stress, stress_contact; ///< total and contact, [3 a + b]
  bool has_stress = false;
};
CrossSection cross_section(const Grid& g, const Sums& sums, std::size_t samples);

/// Box average over (2 hy + 1) x (2 hz + 1) cells (truncated at the grid's ends), with
/// h = floor(D / (2 cell)): a window about one grain wide. Used for max phi and vorticity so a
/// layered basal row does not read as phi > 1 and the velocity is smooth at the grain scale.
std::vector<double> box_smooth(const Grid& g, const std::vector<double>& f);
int smoothing_half_width(double cell) noexcept;

} // namespace chute::dem::diag
