// Cross-section coarse graining (see coarse_graining.hpp for the definitions and conventions).
#include "chute/dem/diagnostics/coarse_graining.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "chute/common/error.hpp"
#include "chute/dem/units.hpp"

namespace chute::dem::diag {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
}

long Axis::fold(long j) const noexcept {
  const long nn = static_cast<long>(n);
  for (int it = 0; it < 64; ++it) { // several reflections only for kernels wider than the grid
    if (j < 0) {
      if (lo == Edge::Open) return -1;
      j = lo == Edge::Periodic ? ((j % nn) + nn) % nn : -1 - j;
    } else if (j >= nn) {
      if (hi == Edge::Open) return -1;
      j = hi == Edge::Periodic ? j % nn : 2 * nn - 1 - j;
    } else {
      return j;
    }
  }
  return -1;
}

Kernel1D::Kernel1D(bool gaussian, double width, double cutoff_in_widths)
    : gaussian_(gaussian), w_(width), c_(width * cutoff_in_widths) {
  if (gaussian_) norm_ = 2.0 * std::erf(c_ / (std::sqrt(2.0) * w_));
}

double Kernel1D::cdf(double u) const noexcept {
  u = std::clamp(u, -c_, c_);
  return std::erf(u / (std::sqrt(2.0) * w_));
}

void Kernel1D::weights(const Axis& a, double p, std::vector<Weight>& out) const {
  if (!gaussian_) {
    const long j = a.fold(static_cast<long>(std::floor(p / a.h)));
    if (j >= 0) out.push_back({j, 1.0});
    return;
  }
  // Truncated Gaussian integrated over each cell; consecutive edge values telescope, so the
  // weights sum to exactly (cdf(c) - cdf(-c)) / norm = 1.
  const long j0 = static_cast<long>(std::floor((p - c_) / a.h));
  const long j1 = static_cast<long>(std::floor((p + c_) / a.h));
  double lower = cdf(static_cast<double>(j0) * a.h - p);
  for (long j = j0; j <= j1; ++j) {
    const double upper = cdf(static_cast<double>(j + 1) * a.h - p);
    const double w = (upper - lower) / norm_;
    lower = upper;
    if (w <= 0.0) continue;
    const long f = a.fold(j);
    if (f >= 0) out.push_back({f, w});
  }
}

void sphere_slab_weights(const Axis& a, double p, double r, std::vector<Weight>& out) {
  // Volume fraction of a sphere below p + u: 1/2 + 3u/(4r) - u^3/(4r^3), u in [-r, r].
  auto below = [r](double u) {
    const double s = std::clamp(u / r, -1.0, 1.0);
    return 0.5 + 0.75 * s - 0.25 * s * s * s;
  };
  const long j0 = static_cast<long>(std::floor((p - r) / a.h));
  const long j1 = static_cast<long>(std::floor((p + r) / a.h));
  double lower = below(static_cast<double>(j0) * a.h - p);
  for (long j = j0; j <= j1; ++j) {
    const double upper = below(static_cast<double>(j + 1) * a.h - p);
    const double w = upper - lower;
    lower = upper;
    if (w <= 0.0) continue;
    const long f = a.fold(j);
    if (f >= 0) out.push_back({f, w});
  }
}

Grid make_grid(const Scene& s) {
  Grid g;
  g.length = s.length;
  g.width = s.width;
  g.periodic_y = s.periodic_y;
  // Cell counts in floating point first: a spacing of 1e-300 must not overflow an integer
  // (parse_scene refuses such grids; this guards scenes built in code).
  const double ny = std::max(1.0, std::round(s.width / s.field_dy));
  const double nz = std::max(1.0, std::ceil(s.field_zmax / s.field_dz - 1e-9));
  if (!(ny * nz <= kMaxFieldCells)) {
    std::ostringstream os;
    os << ny * nz << " cells";
    throw InputError(
        out_of_range_message("output.field_dy/field_dz", os.str(), "at most 5e7 cells"));
  }
  g.y.n = static_cast<std::size_t>(ny);
  g.y.h = s.width / static_cast<double>(g.y.n);
  g.y.lo = g.y.hi = s.periodic_y ? Edge::Periodic : Edge::Mirror;
  g.z.n = static_cast<std::size_t>(nz);
  g.z.h = s.field_dz;
  g.z.lo = Edge::Mirror; // the base
  g.z.hi = Edge::Open;   // the free surface: grains above field_zmax are not on the grid
  return g;
}

void CoarseGrainer::add_particles(const Particles& p, const std::vector<CgTargets>& targets) const {
  std::vector<Weight> wy, wz;
  const std::size_t ny = grid_.y.n;
  for (std::size_t i = 0; i < p.size(); ++i) {
    wy.clear();
    wz.clear();
    kernel_.weights(grid_.y, p.x[i].y, wy);
    kernel_.weights(grid_.z, p.x[i].z, wz);
    const double m = p.m[i], vol = kPi / 6.0 * 8.0 * p.r[i] * p.r[i] * p.r[i];
    const Vec3 v = p.v[i];
    const double mv[3] = {m * v.x, m * v.y, m * v.z};
    const double mvv[6] = {m * v.x * v.x, m * v.x * v.y, m * v.x * v.z,
                           m * v.y * v.y, m * v.y * v.z, m * v.z * v.z};
    for (const Weight& a : wz)
      for (const Weight& b : wy) {
        const double w = a.w * b.w;
        const std::size_t c = static_cast<std::size_t>(a.index) * ny + static_cast<std::size_t>(b.index);
        for (const CgTargets& t : targets) {
          if (t.vol) t.vol[c] += w * vol;
          if (t.mass) t.mass[c] += w * m;
          for (int q = 0; q < 3; ++q)
            if (t.j[q]) t.j[q][c] += w * mv[q];
          for (int q = 0; q < 6; ++q)
            if (t.k[q]) t.k[q][c] += w * mvv[q];
        }
      }
  }
}

void CoarseGrainer::branch_weights(double y0, double z0, double y1, double z1,
                                   std::vector<Weight>& out) const {
  const double dy = y1 - y0, dz = z1 - z0;
  std::vector<Weight> wy, wz;
  if (!kernel_.gaussian()) {
    // Plain bins: the exact fraction of the branch inside each cell, from the parameters at
    // which it crosses the grid lines.
    std::vector<double> ts = {0.0, 1.0};
    auto crossings = [&ts](double a0, double da, double h) {
      if (da == 0.0) return;
      const double lo = std::min(a0, a0 + da), hi = std::max(a0, a0 + da);
      for (double k = std::ceil(lo / h); k * h < hi; k += 1.0) {
        const double t = (k * h - a0) / da;
        if (t > 0.0 && t < 1.0) ts.push_back(t);
      }
    };
    crossings(y0, dy, grid_.y.h);
    crossings(z0, dz, grid_.z.h);
    std::sort(ts.begin(), ts.end());
    for (std::size_t q = 0; q + 1 < ts.size(); ++q) {
      const double len = ts[q + 1] - ts[q];
      if (len <= 0.0) continue;
      const double tm = 0.5 * (ts[q] + ts[q + 1]);
      const long jy = grid_.y.fold(static_cast<long>(std::floor((y0 + tm * dy) / grid_.y.h)));
      const long kz = grid_.z.fold(static_cast<long>(std::floor((z0 + tm * dz) / grid_.z.h)));
      if (jy >= 0 && kz >= 0) out.push_back({kz * static_cast<long>(grid_.y.n) + jy, len});
    }
    return;
  }
  // Gaussian: midpoint rule along the branch with steps <= w/2 (the cell-averaged kernel is
  // smooth on the scale w, so the quadrature error is far below the sampling noise).
  const double step = 0.5 * kernel_.width();
  const int ns = std::max(1, static_cast<int>(std::ceil(std::max(std::abs(dy), std::abs(dz)) / step)));
  const double ws = 1.0 / ns;
  for (int s = 0; s < ns; ++s) {
    const double t = (s + 0.5) * ws;
    wy.clear();
    wz.clear();
    kernel_.weights(grid_.y, y0 + t * dy, wy);
    kernel_.weights(grid_.z, z0 + t * dz, wz);
    for (const Weight& a : wz)
      for (const Weight& b : wy)
        out.push_back({a.index * static_cast<long>(grid_.y.n) + b.index, ws * a.w * b.w});
  }
}

void CoarseGrainer::add_contacts(const std::vector<ContactRecord>& records,
                                 const std::array<double*, 9>& stress) const {
  std::vector<Weight> w;
  for (const ContactRecord& c : records) {
    const Vec3 l = c.xi - c.xj;
    const double fl[9] = {c.force.x * l.x, c.force.x * l.y, c.force.x * l.z,
                          c.force.y * l.x, c.force.y * l.y, c.force.y * l.z,
                          c.force.z * l.x, c.force.z * l.y, c.force.z * l.z};
    w.clear();
    branch_weights(c.xj.y, c.xj.z, c.xi.y, c.xi.z, w);
    for (const Weight& q : w) {
      const std::size_t cell = static_cast<std::size_t>(q.index);
      for (int a = 0; a < 9; ++a) stress[a][cell] += q.w * fl[a];
    }
  }
}

CrossSection cross_section(const Grid& g, const Sums& sums, std::size_t samples) {
  CrossSection f;
  const std::size_t n = g.cells();
  const double norm = samples > 0 ? 1.0 / (static_cast<double>(samples) * g.length * g.y.h * g.z.h) : kNaN;
  auto get = [&](const char* name) -> const std::vector<double>* {
    auto it = sums.find(name);
    return it == sums.end() ? nullptr : &it->second;
  };
  const auto *vol = get("vol"), *mass = get("mass"), *jx = get("jx"), *jy = get("jy"), *jz = get("jz");
  if (!vol || !mass) return f;
  f.phi.assign(n, 0.0);
  f.rho.assign(n, 0.0);
  f.vx.assign(n, kNaN);
  f.vy.assign(n, kNaN);
  f.vz.assign(n, kNaN);
  f.Ttr.assign(n, kNaN);
  for (auto& t : f.T) t.assign(n, kNaN);
  static const char* kNames[6] = {"kxx", "kxy", "kxz", "kyy", "kyz", "kzz"};
  std::array<const std::vector<double>*, 6> k{};
  for (int q = 0; q < 6; ++q) k[q] = get(kNames[q]);
  const bool have_k = k[0] && k[5];
  for (std::size_t c = 0; c < n; ++c) {
    f.phi[c] = (*vol)[c] * norm;
    f.rho[c] = (*mass)[c] * norm;
    const double M = (*mass)[c];
    if (!(M > 0.0) || !jx) continue;
    const double V[3] = {(*jx)[c] / M, (*jy)[c] / M, (*jz)[c] / M};
    f.vx[c] = V[0];
    f.vy[c] = V[1];
    f.vz[c] = V[2];
    if (!have_k) continue;
    static const int ia[6] = {0, 0, 0, 1, 1, 2}, ib[6] = {0, 1, 2, 1, 2, 2};
    for (int q = 0; q < 6; ++q) f.T[q][c] = (*k[q])[c] / M - V[ia[q]] * V[ib[q]];
    f.Ttr[c] = (f.T[0][c] + f.T[3][c] + f.T[5][c]) / 3.0;
  }
  static const char* kStress[9] = {"sxx", "sxy", "sxz", "syx", "syy", "syz", "szx", "szy", "szz"};
  if (get(kStress[0]) && have_k) {
    f.has_stress = true;
    static const int sym[9] = {0, 1, 2, 1, 3, 4, 2, 4, 5}; // full index -> symmetric kinetic index
    for (int a = 0; a < 9; ++a) {
      const auto& sc = *get(kStress[a]);
      f.stress_contact[a].assign(n, 0.0);
      f.stress[a].assign(n, 0.0);
      for (std::size_t c = 0; c < n; ++c) {
        f.stress_contact[a][c] = sc[c] * norm;
        const double kin = std::isfinite(f.T[sym[a]][c]) ? f.rho[c] * f.T[sym[a]][c] : 0.0;
        f.stress[a][c] = f.stress_contact[a][c] + kin;
      }
    }
  }
  return f;
}

int smoothing_half_width(double cell) noexcept {
  return static_cast<int>(std::floor(0.5 / cell + 1e-9));
}

std::vector<double> box_smooth(const Grid& g, const std::vector<double>& f) {
  const long ny = static_cast<long>(g.y.n), nz = static_cast<long>(g.z.n);
  const int hy = smoothing_half_width(g.y.h), hz = smoothing_half_width(g.z.h);
  std::vector<double> tmp(f.size(), 0.0), out(f.size(), 0.0);
  // Separable: along y, then along z; the mean over the cells inside the grid.
  for (long k = 0; k < nz; ++k)
    for (long j = 0; j < ny; ++j) {
      double s = 0;
      int cnt = 0;
      for (long d = -hy; d <= hy; ++d) {
        long jj = j + d;
        if (g.periodic_y) jj = ((jj % ny) + ny) % ny;
        else if (jj < 0 || jj >= ny) continue;
        s += f[k * ny + jj];
        ++cnt;
      }
      tmp[k * ny + j] = s / cnt;
    }
  for (long k = 0; k < nz; ++k)
    for (long j = 0; j < ny; ++j) {
      double s = 0;
      int cnt = 0;
      for (long d = -hz; d <= hz; ++d) {
        const long kk = k + d;
        if (kk < 0 || kk >= nz) continue;
        s += tmp[kk * ny + j];
        ++cnt;
      }
      out[k * ny + j] = s / cnt;
    }
  return out;
}

} // namespace chute::dem::diag
