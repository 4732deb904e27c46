// Boundary friction, load, velocities, spin and slip (see boundaries.hpp).
#include "chute/dem/diagnostics/boundaries.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace chute::dem::diag {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
const char* const kBinFields[5] = {"_n", "_vx", "_vy", "_vz", "_v2"};
} // namespace

std::size_t base_bins(const Grid& g) noexcept {
  return std::max<std::size_t>(1, static_cast<std::size_t>(std::llround(g.width)));
}
std::size_t wall_bins(const Grid& g) noexcept {
  return std::max<std::size_t>(1, static_cast<std::size_t>(std::ceil(g.z.extent() - 1e-9)));
}

std::array<Vec3, 3> wall_forces_from_records(const std::vector<ContactRecord>& records) {
  std::array<Vec3, 3> f{};
  for (const ContactRecord& c : records)
    if (c.j < 0) f[static_cast<std::size_t>(-1 - c.j)] -= c.force;
  return f;
}

void add_boundary_sample(const Grid& g, const Particles& p, const StepTally& tally, Series& s,
                         const std::vector<Sums*>& bins) {
  const char* axes[3] = {"_x", "_y", "_z"};
  const char* walls[3] = {"Fb", "Flo", "Fhi"};
  for (int w = 0; w < 3; ++w) {
    const Vec3 f = tally.wall_force[w];
    s[std::string(walls[w]) + axes[0]].push_back(f.x);
    s[std::string(walls[w]) + axes[1]].push_back(f.y);
    s[std::string(walls[w]) + axes[2]].push_back(f.z);
  }
  const std::size_t nb = base_bins(g), nw = wall_bins(g);
  const double bw = g.width / static_cast<double>(nb);
  std::vector<std::array<double*, 5>> bb, ww;
  for (Sums* t : bins) {
    std::array<double*, 5> a{}, b{};
    for (int q = 0; q < 5; ++q) {
      auto& va = (*t)[std::string("bb") + kBinFields[q]];
      va.resize(nb, 0.0);
      a[q] = va.data();
      auto& vb = (*t)[std::string("bw") + kBinFields[q]];
      vb.resize(nw, 0.0);
      b[q] = vb.data();
    }
    bb.push_back(a);
    ww.push_back(b);
  }
  double b[8] = {}, w[8] = {}; // n, vx, vy|vn, vz, gx, gy|gn, gz, spin
  auto add_bin = [](std::vector<std::array<double*, 5>>& t, std::size_t j, const Vec3& v3) {
    for (auto& a : t) {
      a[0][j] += 1;
      a[1][j] += v3.x;
      a[2][j] += v3.y;
      a[3][j] += v3.z;
      a[4][j] += norm2(v3);
    }
  };
  for (std::size_t i = 0; i < p.size(); ++i) {
    const Vec3 x = p.x[i], v = p.v[i], om = p.w[i];
    const double r = p.r[i];
    if (x.z - r < kTouchTolerance) {
      // n = +z: omega x n = (omega_y, -omega_x, 0).
      const Vec3 slip{v.x - r * om.y, v.y + r * om.x, v.z};
      const double vals[8] = {1, v.x, v.y, v.z, slip.x, slip.y, slip.z, om.y};
      for (int q = 0; q < 8; ++q) b[q] += vals[q];
      std::size_t j = 0;
      if (g.periodic_y) {
        const double yy = x.y - std::floor(x.y / g.width) * g.width;
        j = std::min(nb - 1, static_cast<std::size_t>(yy / bw));
      } else {
        j = static_cast<std::size_t>(std::clamp(std::floor(x.y / bw), 0.0, double(nb - 1)));
      }
      add_bin(bb, j, v);
    }
    if (g.periodic_y) continue;
    for (int side = 0; side < 2; ++side) {
      const double gap = side == 0 ? x.y - r : g.width - x.y - r;
      if (!(gap < kTouchTolerance)) continue;
      const double sgn = side == 0 ? 1.0 : -1.0; // n = sgn * y
      // omega x n = sgn (-omega_z, 0, omega_x); components kept as (x, along n, z).
      const Vec3 wxn{-sgn * om.z, 0.0, sgn * om.x};
      const Vec3 slip = v - r * wxn;
      const double vals[8] = {1, v.x, sgn * v.y, v.z, slip.x, sgn * slip.y, slip.z, wxn.x};
      for (int q = 0; q < 8; ++q) w[q] += vals[q];
      const std::size_t k = static_cast<std::size_t>(std::clamp(std::floor(x.z), 0.0, double(nw - 1)));
      add_bin(ww, k, Vec3{v.x, sgn * v.y, v.z});
    }
  }
  const char* bn[8] = {"b_n", "b_vx", "b_vy", "b_vz", "b_gx", "b_gy", "b_gz", "b_spin"};
  const char* wn[8] = {"w_n", "w_vx", "w_vn", "w_vz", "w_gx", "w_gn", "w_gz", "w_spin"};
  for (int q = 0; q < 8; ++q) {
    s[bn[q]].push_back(b[q]);
    if (!g.periodic_y) s[wn[q]].push_back(w[q]);
  }
}

double touching_temperature(const Sums& s, const char* prefix) {
  auto get = [&](const char* f) -> const std::vector<double>* {
    auto it = s.find(std::string(prefix) + f);
    return it == s.end() ? nullptr : &it->second;
  };
  const auto *n = get("_n"), *vx = get("_vx"), *vy = get("_vy"), *vz = get("_vz"), *v2 = get("_v2");
  if (!n || !vx || !vy || !vz || !v2) return kNaN;
  double e = 0, cnt = 0;
  for (std::size_t j = 0; j < n->size(); ++j) {
    const double c = (*n)[j];
    if (!(c > 0)) continue;
    e += (*v2)[j] - ((*vx)[j] * (*vx)[j] + (*vy)[j] * (*vy)[j] + (*vz)[j] * (*vz)[j]) / c;
    cnt += c;
  }
  return cnt > 0 ? e / (3.0 * cnt) : kNaN;
}

void boundary_scalars(const BoundaryContext& ctx, const Series& s, const Sums& total,
                      std::size_t samples, const std::vector<Block>& blocks,
                      std::map<std::string, runfile::Scalar>& out) {
  auto S = [&](const char* k) -> const std::vector<double>& {
    static const std::vector<double> empty;
    auto it = s.find(k);
    return it == s.end() ? empty : it->second;
  };
  if (S("Fb_x").empty()) return;
  const std::size_t n = S("Fb_x").size();
  const double cth = std::cos(ctx.angle), tth = std::tan(ctx.angle), sth = std::sin(ctx.angle);
  const double weight_n = ctx.mass * cth; // M g cos th (g = 1)
  std::vector<double> Nb(n), Fbt(n), Fwx(n), Nw(n), Fwt(n), lam(n);
  for (std::size_t k = 0; k < n; ++k) {
    Nb[k] = -S("Fb_z")[k];
    Fbt[k] = std::hypot(S("Fb_x")[k], S("Fb_y")[k]);
    Fwx[k] = S("Flo_x")[k] + S("Fhi_x")[k];
    Nw[k] = -S("Flo_y")[k] + S("Fhi_y")[k];
    Fwt[k] = std::hypot(S("Flo_x")[k], S("Flo_z")[k]) + std::hypot(S("Fhi_x")[k], S("Fhi_z")[k]);
    lam[k] = Nw[k] / weight_n;
  }
  out["mu_b"] = ratio_of(S("Fb_x"), Nb);
  out["mu_b_tangential"] = ratio_of(Fbt, Nb);
  out["basal_load"] = mean_of([&] {
    std::vector<double> v(n);
    for (std::size_t k = 0; k < n; ++k) v[k] = Nb[k] / weight_n;
    return v;
  }());
  const double fr_scale = 1.0 / std::sqrt(ctx.holdup * cth);
  auto scaled = [](runfile::Scalar a, double f) { return runfile::Scalar{a.value * f, a.stderr_ * f}; };
  auto norm_mean = [](const std::vector<double>& m) {
    return m[0] > 0 ? std::sqrt(m[1] * m[1] + m[2] * m[2] + m[3] * m[3]) / m[0] : kNaN;
  };
  out["V_b"] = ratio_of(S("b_vx"), S("b_n"));
  out["Fr_b"] = scaled(out["V_b"], fr_scale);
  out["omega_b"] = ratio_of(S("b_spin"), S("b_n"));
  out["g_b"] = function_of_means({&S("b_n"), &S("b_gx"), &S("b_gy"), &S("b_gz")}, norm_mean);
  out["T_b"] = jackknife(total, samples, blocks,
                         [](const Sums& x, std::size_t) { return touching_temperature(x, "bb"); });
  out["momentum_residual"] = function_of_means({&S("Fb_x"), &Fwx}, [&](const std::vector<double>& m) {
    return (ctx.mass * sth - m[0] - (ctx.side_walls ? m[1] : 0.0)) / weight_n;
  });
  if (!ctx.side_walls) {
    out["balance_residual"] = function_of_means({&S("Fb_x"), &Nb}, [&](const std::vector<double>& m) {
      return tth - m[0] / m[1];
    });
    return;
  }
  out["mu_w"] = ratio_of(Fwx, Nw);
  out["mu_w_tangential"] = ratio_of(Fwt, Nw);
  out["lambda"] = mean_of(lam);
  out["V_w"] = ratio_of(S("w_vx"), S("w_n"));
  out["Fr_w"] = scaled(out["V_w"], fr_scale);
  out["omega_w"] = ratio_of(S("w_spin"), S("w_n"));
  out["g_w"] = function_of_means({&S("w_n"), &S("w_gx"), &S("w_gn"), &S("w_gz")}, norm_mean);
  out["T_w"] = jackknife(total, samples, blocks,
                         [](const Sums& x, std::size_t) { return touching_temperature(x, "bw"); });
  // tan th - mu_b - mu_w lambda with mu_b = <F_bx>/<N_b>, mu_w = <F_wx>/<N_w>, lambda = <N_w>/(M g cos th).
  out["balance_residual"] = function_of_means(
      {&S("Fb_x"), &Nb, &Fwx, &Nw}, [&](const std::vector<double>& m) {
        return tth - m[0] / m[1] - (m[2] / m[3]) * (m[3] / weight_n);
      });
}

} // namespace chute::dem::diag
