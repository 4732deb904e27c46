// The closures of the reduced model besides mu(Fr): boundary velocities (paper, eq. vbw_eq),
// the slip correlation (paper, sec. 6) and the side-wall load (closures.hpp WallLoad).
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>

#include "chute/calibration/fits.hpp"
#include "chute/common/error.hpp"

namespace chute::calibration {

namespace {
constexpr double kDeg = std::numbers::pi / 180.0;

std::string fmt(double v) {
  std::ostringstream os;
  os.precision(3);
  os << v;
  return os.str();
}

bool has_with_error(const runfile::RunSummary& s, const std::string& key) {
  const double e = s.stderr_of(key);
  return s.has(key) && e > 0.0 && std::isfinite(e);
}

// Renames the two parameters of a line fit.
void rename(FitResult& r, const std::string& slope, const std::string& intercept) {
  r.params[0].name = slope;
  r.params[1].name = intercept;
}

} // namespace

FitResult fit_boundary_velocity(const std::vector<runfile::RunSummary>& runs, Boundary which,
                                double alpha, std::vector<SkippedInput>& skipped) {
  const std::string key = which == Boundary::basal ? "V_b" : "V_w";
  std::vector<double> x, y, sigma;
  for (const auto& s : runs) {
    if (!has_with_error(s, key) || !s.has("V_L") || !(s.holdup > 0.0)) {
      skipped.push_back({s.path, key + " relation: needs " + key + " with a positive " + key +
                                     "_stderr, V_L and holdup"});
      continue;
    }
    x.push_back(s.value("V_L") / std::pow(s.holdup, alpha)); // paper, eq. vbw_eq
    y.push_back(s.value(key));
    sigma.push_back(s.stderr_of(key));
  }
  FitResult r = fit_line(x, y, sigma, key + " vs V_L/H^alpha");
  rename(r, "slope", "intercept");
  r.warnings.push_back("errors of V_L are neglected (only those of " + key + " weight the fit)");
  return r;
}

namespace {
// Fr_w = Fr_L (r0 + (1 - r0) s), s = Fr_L^2/(Fr_L^2 + F1^2) (eq. (V1)); internal (r0, ln F1).
class WallVelocityResidual final : public Residual {
public:
  WallVelocityResidual(std::vector<double> fr_l, std::vector<double> fr_w)
      : x_(std::move(fr_l)), y_(std::move(fr_w)) {}
  std::size_t n() const override { return x_.size(); }
  std::size_t p() const override { return 2; }
  std::vector<std::string> names() const override { return {"r0", "f1"}; }
  static laws::SaturatingWallVelocity law(const double* u) noexcept {
    return {u[0], std::exp(u[1])};
  }
  void evaluate(const double* u, double* f) const noexcept override {
    const auto w = law(u);
    for (std::size_t i = 0; i < x_.size(); ++i) f[i] = w.froude(x_[i]) - y_[i];
  }
  void jacobian(const double* u, double* jac) const noexcept override {
    const auto w = law(u);
    for (std::size_t i = 0; i < x_.size(); ++i) {
      jac[i * 2] = w.d_dr0(x_[i]);
      jac[i * 2 + 1] = w.d_df1(x_[i]) * w.f1; // d/d ln F1
    }
  }
  void to_physical(const double* u, double* x, double* dxdu) const noexcept override {
    x[0] = u[0];
    x[1] = std::exp(u[1]);
    dxdu[0] = 1.0;
    dxdu[1] = x[1];
  }
  void to_internal(const double* x, double* u) const noexcept override {
    u[0] = x[0];
    u[1] = std::log(x[1]);
  }
  double identifiability_scale(std::size_t j, const double* x) const noexcept override {
    return j == 0 ? std::max(std::abs(x[0]), 0.05) : std::abs(x[1]);
  }

private:
  std::vector<double> x_, y_;
};
} // namespace

FitResult fit_wall_velocity_saturating(const std::vector<runfile::RunSummary>& runs,
                                       std::vector<SkippedInput>& skipped,
                                       const FitOptions& options) {
  std::vector<double> x, y, sigma;
  for (const auto& s : runs) {
    if (!has_with_error(s, "V_w") || !s.has("V_L") || !(s.holdup > 0.0) ||
        !(s.value("V_L") > 0.0)) {
      skipped.push_back({s.path, "V_w relation (froude_saturating): needs V_w with a positive "
                                 "V_w_stderr, V_L > 0 and holdup"});
      continue;
    }
    const double sc = std::sqrt(s.holdup * std::cos(s.angle_deg * kDeg)); // sqrt(g H cos theta)
    x.push_back(s.value("V_L") / sc);
    y.push_back(s.value("V_w") / sc);
    sigma.push_back(s.stderr_of("V_w") / sc);
  }
  if (x.size() < 3)
    throw InputError("V_w relation (froude_saturating): the fit of Fr_w = Fr_L (r0 + (1 - r0) "
                     "Fr_L^2/(Fr_L^2 + F1^2)) needs at least 3 runs with V_w (positive "
                     "V_w_stderr), V_L > 0 and holdup; got " +
                     std::to_string(x.size()));
  // Start: F1 on a log grid over the data's Fr_L, r0 at each by weighted least squares (the law
  // is linear in r0), the lowest chi2 kept; GSL refines both.
  const auto [lo, hi] = std::minmax_element(x.begin(), x.end());
  double best_chi2 = std::numeric_limits<double>::infinity(), r0 = 0.4, f1 = *hi;
  for (int k = 0; k <= 40; ++k) {
    const double f = *lo / 3.0 * std::pow(9.0 * *hi / *lo, k / 40.0);
    double saa = 0, sab = 0;
    for (std::size_t i = 0; i < x.size(); ++i) {
      const double s2 = x[i] * x[i] / (x[i] * x[i] + f * f), w = 1.0 / (sigma[i] * sigma[i]);
      const double a = x[i] * (1.0 - s2), b = y[i] - x[i] * s2;
      saa += w * a * a, sab += w * a * b;
    }
    const double r = sab / saa;
    const laws::SaturatingWallVelocity law{r, f};
    double chi2 = 0;
    for (std::size_t i = 0; i < x.size(); ++i)
      chi2 += std::pow((law.froude(x[i]) - y[i]) / sigma[i], 2);
    if (chi2 < best_chi2) best_chi2 = chi2, r0 = r, f1 = f;
  }
  WallVelocityResidual res(x, y);
  NlinearFit fit(res, sigma, options);
  FitResult r = fit.solve({r0, f1});
  r.model = "Fr_w = Fr_L (r0 + (1 - r0) Fr_L^2/(Fr_L^2 + F1^2))";
  r.warnings.push_back("errors of V_L are neglected (only those of V_w weight the fit)");
  if (r.ok() && !(r.value("r0") >= 0.0 && r.value("r0") <= 1.0))
    r.warnings.push_back("r0 = " + fmt(r.value("r0")) +
                         " is outside [0, 1], which the calibration reader refuses (the wall "
                         "layer neither outruns the core nor runs backwards)");
  return r;
}

FitResult fit_slip(const std::vector<runfile::RunSummary>& runs, double min_fr,
                   std::vector<SkippedInput>& skipped) {
  std::vector<double> x, y, sigma;
  std::size_t dense = 0;
  for (const auto& s : runs) {
    if (!s.has("g_b") || !s.has("T_b") || !(s.value("T_b") > 0.0)) {
      skipped.push_back({s.path, "slip relation: needs g_b and T_b > 0"});
      continue;
    }
    double fr = std::numeric_limits<double>::quiet_NaN(), e = fr;
    if (has_with_error(s, "Fr_b")) {
      fr = s.value("Fr_b");
      e = s.stderr_of("Fr_b");
    } else if (has_with_error(s, "V_b") && s.holdup > 0) {
      const double scale = std::sqrt(s.holdup * std::cos(s.angle_deg * kDeg));
      fr = s.value("V_b") / scale;
      e = s.stderr_of("V_b") / scale;
    } else {
      skipped.push_back(
          {s.path, "slip relation: needs Fr_b (or V_b) with a positive standard error"});
      continue;
    }
    if (fr < min_fr) {
      ++dense;
      continue;
    }
    x.push_back(s.value("g_b") / std::sqrt(s.value("T_b")));
    y.push_back(fr);
    sigma.push_back(e);
  }
  FitResult r = fit_line(x, y, sigma, "Fr_b vs g_b/sqrt(T_b)");
  rename(r, "slope", "intercept");
  if (dense)
    r.warnings.push_back(std::to_string(dense) + " run(s) with Fr_b < " + fmt(min_fr) +
                         " left out (paper: the correlation fails for dense flows); selecting on "
                         "the fitted Fr_b biases the line slightly near the cut");
  return r;
}

namespace {

// lambda/lambda_h = c0 + c1 Fr^p with p free: J = [1, Fr^p, c1 Fr^p ln Fr].
class WallLoadResidual final : public Residual {
public:
  WallLoadResidual(std::vector<double> fr, std::vector<double> y)
      : fr_(std::move(fr)), y_(std::move(y)) {}
  std::size_t n() const override { return fr_.size(); }
  std::size_t p() const override { return 3; }
  std::vector<std::string> names() const override { return {"c0", "c1", "p"}; }
  void evaluate(const double* c, double* f) const noexcept override {
    for (std::size_t i = 0; i < fr_.size(); ++i)
      f[i] = c[0] + c[1] * std::pow(fr_[i], c[2]) - y_[i];
  }
  void jacobian(const double* c, double* jac) const noexcept override {
    for (std::size_t i = 0; i < fr_.size(); ++i) {
      const double q = std::pow(fr_[i], c[2]);
      jac[i * 3] = 1.0;
      jac[i * 3 + 1] = q;
      jac[i * 3 + 2] = c[1] * q * std::log(fr_[i]);
    }
  }
  double identifiability_scale(std::size_t j, const double* c) const noexcept override {
    return j == 0 ? std::abs(c[0]) : j == 1 ? 0.0 : std::max(std::abs(c[2]), 0.5);
  }

private:
  std::vector<double> fr_, y_;
};

// Expands a fit with parameters (c0, c1[, p]) to (c0, c1, p, phi) with a 4x4 covariance.
FitResult expand_wall_load(FitResult r, double p_fixed, double phi) {
  const std::size_t k = r.params.size();
  std::vector<double> c(16, 0.0);
  for (std::size_t i = 0; i < k; ++i)
    for (std::size_t j = 0; j < k; ++j) c[i * 4 + j] = r.covariance[i * k + j];
  r.covariance = c;
  if (k == 2) r.params.push_back({"p", p_fixed, 0.0, true});
  r.params.push_back({"phi", phi, 0.0, true});
  return r;
}

} // namespace

FitResult fit_wall_load(const std::vector<runfile::RunSummary>& runs, const WallLoadOptions& opt,
                        std::vector<SkippedInput>& skipped) {
  std::vector<double> fr, y, sigma;
  for (const auto& s : runs) {
    if (!has_with_error(s, "lambda") || !s.has("V_L") || !(s.width > 0.0) || !(s.holdup > 0.0)) {
      skipped.push_back({s.path, "wall load: needs lambda with a positive lambda_stderr, V_L, "
                                 "holdup and a finite width (not periodic in y)"});
      continue;
    }
    laws::WallLoad wl;
    wl.phi = opt.phi;
    const double lh = wl.hydrostatic(s.holdup, s.width); // lambda_h = H/(phi W)
    const double f = laws::froude(s.value("V_L"), s.holdup, s.angle_deg * kDeg);
    if (!(f > 0.0)) {
      skipped.push_back(
          {s.path, "wall load: Fr = V_L/sqrt(H cos theta) = " + fmt(f) + " (must be > 0)"});
      continue;
    }
    fr.push_back(f);
    y.push_back(s.value("lambda") / lh);
    sigma.push_back(s.stderr_of("lambda") / lh);
  }
  if (fr.size() <= 2)
    throw InputError("wall load: the fit of lambda/lambda_h = c0 + c1 Fr^p needs at least 3 runs "
                     "with lambda and a finite width; got " +
                     std::to_string(fr.size()));

  auto fixed_p = [&](double p) {
    std::vector<double> x;
    for (double f : fr) x.push_back(std::pow(f, p));
    FitResult r = fit_line(x, y, sigma, "lambda/lambda_h = c0 + c1 Fr^p", opt.fit);
    // the line's slope is c1 and its intercept c0: reorder to (c0, c1)
    std::swap(r.params[0], r.params[1]);
    std::swap(r.covariance[0], r.covariance[3]);
    r.params[0].name = "c0";
    r.params[1].name = "c1";
    return r;
  };
  FitResult f1 = fixed_p(1.0), f2 = fixed_p(2.0);
  FitResult best = f2.chi2 < f1.chi2 ? f2 : f1;
  const double best_p = f2.chi2 < f1.chi2 ? 2.0 : 1.0;

  std::string why_not_free;
  if (fr.size() > 3) {
    WallLoadResidual res(fr, y);
    NlinearFit fit(res, sigma, opt.fit);
    FitResult free = fit.solve({best.params[0].value, best.params[1].value, best_p});
    free.model = "lambda/lambda_h = c0 + c1 Fr^p";
    const double p = free.value("p"), sp = free.stderr_of("p");
    if (free.ok() && sp < opt.p_free_max_rel * std::abs(p) && p > 0.0) {
      free.warnings.push_back("p fitted free: " + fmt(p) + " +- " + fmt(sp));
      return expand_wall_load(free, p, opt.phi);
    }
    why_not_free = free.ok() ? "stderr(p) = " + fmt(sp) + " is not below " +
                                   fmt(100 * opt.p_free_max_rel) + " % of p = " + fmt(p)
                             : (free.problems.empty() ? free.reason : free.problems.front());
  } else {
    why_not_free = "too few runs (" + std::to_string(fr.size()) + ") for 3 parameters";
  }
  best.warnings.push_back("p fixed at " + fmt(best_p) + " (chi2 " + fmt(f1.chi2) + " for p = 1, " +
                          fmt(f2.chi2) + " for p = 2); free p not used: " + why_not_free);
  if (best.ok() && !(std::abs(best.params[1].value) > 2.0 * best.params[1].stderr_))
    best.warnings.push_back("c1 is within 2 sigma of 0: the data are consistent with the "
                            "hydrostatic load lambda = lambda_h c0");
  return expand_wall_load(best, best_p, opt.phi);
}

namespace {
struct WeightedMean {
  double value, stderr_, chi2_dof;
};
// K of lambda = 2 K z_cm / W: the weighted mean (a line of zero slope); its chi2/dof says whether
// one K fits all, and scatter beyond the errors (a K that varies from run to run) widens its error.
WeightedMean weighted_mean(const std::vector<double>& k, const std::vector<double>& sk) {
  double sw = 0, swk = 0, chi2 = 0;
  for (std::size_t i = 0; i < k.size(); ++i) sw += 1 / (sk[i] * sk[i]), swk += k[i] / (sk[i] * sk[i]);
  const double kk = swk / sw;
  for (std::size_t i = 0; i < k.size(); ++i) chi2 += (k[i] - kk) * (k[i] - kk) / (sk[i] * sk[i]);
  const double dof = chi2 / double(k.size() - 1);
  return {kk, std::sqrt(std::max(1.0, dof) / sw), dof};
}

// e = a Fr^p - data (the flow's expansion, 2 phi z_cm / H - 1).
class ExpansionResidual final : public Residual {
public:
  ExpansionResidual(std::vector<double> fr, std::vector<double> e)
      : fr_(std::move(fr)), e_(std::move(e)) {}
  std::size_t n() const override { return fr_.size(); }
  std::size_t p() const override { return 2; }
  std::vector<std::string> names() const override { return {"a", "p"}; }
  void evaluate(const double* c, double* f) const noexcept override {
    for (std::size_t i = 0; i < fr_.size(); ++i) f[i] = c[0] * std::pow(fr_[i], c[1]) - e_[i];
  }
  void jacobian(const double* c, double* jac) const noexcept override {
    for (std::size_t i = 0; i < fr_.size(); ++i) {
      const double q = std::pow(fr_[i], c[1]);
      jac[i * 2] = q;
      jac[i * 2 + 1] = c[0] * q * std::log(fr_[i]);
    }
  }
  double identifiability_scale(std::size_t j, const double* c) const noexcept override {
    return j == 0 ? std::abs(c[0]) : std::max(std::abs(c[1]), 0.5);
  }

private:
  std::vector<double> fr_, e_;
};
} // namespace

FitResult fit_wall_load_moment(const std::vector<runfile::RunSummary>& runs,
                               const WallLoadOptions& opt, std::vector<SkippedInput>& skipped) {
  std::vector<double> fr, k, sk, e, se;
  for (const auto& s : runs) {
    if (!has_with_error(s, "lambda") || !has_with_error(s, "z_cm") || !s.has("V_L") ||
        !(s.width > 0.0) || !(s.holdup > 0.0) || !(s.value("z_cm") > 0.0)) {
      skipped.push_back({s.path, "wall load (moment): needs lambda and z_cm with positive "
                                 "standard errors, V_L, holdup and a finite width"});
      continue;
    }
    const double f = laws::froude(s.value("V_L"), s.holdup, s.angle_deg * kDeg);
    if (!(f > 0.0)) {
      skipped.push_back({s.path, "wall load (moment): Fr = " + fmt(f) + " (must be > 0)"});
      continue;
    }
    const double lam = s.value("lambda"), z = s.value("z_cm");
    const double rl = s.stderr_of("lambda") / lam, rz = s.stderr_of("z_cm") / z;
    fr.push_back(f);
    k.push_back(lam * s.width / (2.0 * z)); // lambda = 2 K z_cm / W
    sk.push_back(k.back() * std::sqrt(rl * rl + rz * rz));
    e.push_back(2.0 * opt.phi * z / s.holdup - 1.0);
    se.push_back(2.0 * opt.phi * s.stderr_of("z_cm") / s.holdup);
  }
  if (fr.size() <= 2)
    throw InputError("wall load (moment): needs at least 3 runs with lambda, z_cm and a finite "
                     "width; got " + std::to_string(fr.size()) +
                     " (z_cm comes with chute dem export)");
  const WeightedMean km = weighted_mean(k, sk);
  const double kk = km.value, k_err = km.stderr_, k_dof = km.chi2_dof;

  ExpansionResidual res(fr, e);
  NlinearFit fit(res, se, opt.fit);
  FitResult x = fit.solve({0.01, 1.5});
  FitResult r = x;
  r.model = "lambda/lambda_h = K (1 + a Fr^p): K from lambda W / (2 z_cm), a and p from "
            "2 phi z_cm / H - 1 (moment route)";
  if (!x.ok()) {
    r.problems.insert(r.problems.begin(), "the expansion fit 2 phi z_cm/H - 1 = a Fr^p failed");
    return r; // (a, p) as fitted: not usable, not written
  }
  const double a = x.value("a"), p = x.value("p");
  const double va = x.cov("a", "a"), vp = x.cov("p", "p"), vap = x.cov("a", "p");
  // (c0, c1, p) = (K, K a, p), K independent of (a, p): the covariance by propagation.
  const double vk = k_err * k_err;
  r.params = {{"c0", kk, k_err, false},
              {"c1", kk * a, std::sqrt(a * a * vk + kk * kk * va), false},
              {"p", p, std::sqrt(vp), false}};
  r.covariance = {vk,     a * vk,               0.0,
                  a * vk, a * a * vk + kk * kk * va, kk * vap,
                  0.0,    kk * vap,             vp};
  r.warnings.push_back("K = " + fmt(kk) + " +- " + fmt(k_err) + " over " +
                       std::to_string(k.size()) + " runs, chi2/dof of one K = " + fmt(k_dof) +
                       "; expansion a = " + fmt(a) + " +- " + fmt(std::sqrt(va)) + ", p = " +
                       fmt(p) + " +- " + fmt(std::sqrt(vp)) + " (chi2/dof " + fmt(x.chi2_dof) +
                       ")");
  return expand_wall_load(r, p, opt.phi);
}

namespace {
// r = a x - rise: the rise of the centre of mass, z_cm - H/(2 phi), against x = V_L^2/(g cos theta)
// (docs/calibration.md, eq. (W2)); linear, so GSL's solver lands in one step.
class RiseResidual final : public Residual {
public:
  RiseResidual(std::vector<double> x, std::vector<double> rise)
      : x_(std::move(x)), rise_(std::move(rise)) {}
  std::size_t n() const override { return x_.size(); }
  std::size_t p() const override { return 1; }
  std::vector<std::string> names() const override { return {"a"}; }
  void evaluate(const double* c, double* f) const noexcept override {
    for (std::size_t i = 0; i < x_.size(); ++i) f[i] = c[0] * x_[i] - rise_[i];
  }
  void jacobian(const double*, double* jac) const noexcept override {
    for (std::size_t i = 0; i < x_.size(); ++i) jac[i] = x_[i];
  }
  double identifiability_scale(std::size_t, const double* c) const noexcept override {
    return std::abs(c[0]);
  }

private:
  std::vector<double> x_, rise_;
};
} // namespace

FitResult fit_wall_load_expansion(const std::vector<runfile::RunSummary>& runs,
                                  const WallLoadOptions& opt, std::vector<SkippedInput>& skipped) {
  std::vector<double> k, sk, x, rise, sr;
  for (const auto& s : runs) {
    if (!has_with_error(s, "lambda") || !has_with_error(s, "z_cm") || !s.has("V_L") ||
        !(s.width > 0.0) || !(s.holdup > 0.0) || !(s.value("z_cm") > 0.0)) {
      skipped.push_back({s.path, "wall load (expansion): needs lambda and z_cm with positive "
                                 "standard errors, V_L, holdup and a finite width"});
      continue;
    }
    const double lam = s.value("lambda"), z = s.value("z_cm"), v = s.value("V_L");
    const double rl = s.stderr_of("lambda") / lam, rz = s.stderr_of("z_cm") / z;
    k.push_back(lam * s.width / (2.0 * z)); // (W1)
    sk.push_back(k.back() * std::sqrt(rl * rl + rz * rz));
    x.push_back(v * v / std::cos(s.angle_deg * kDeg)); // (W2): V_L^2 / (g cos theta)
    rise.push_back(z - s.holdup / (2.0 * opt.phi));
    sr.push_back(s.stderr_of("z_cm"));
  }
  if (k.size() <= 2)
    throw InputError("wall load (expansion): needs at least 3 runs with lambda, z_cm and a finite "
                     "width; got " + std::to_string(k.size()) +
                     " (z_cm comes with chute dem export)");
  const WeightedMean km = weighted_mean(k, sk);
  RiseResidual res(x, rise);
  NlinearFit fit(res, sr, opt.fit);
  FitResult r = fit.solve({0.0});
  r.model = "lambda = 2 K z_cm / W, z_cm = H/(2 phi) + a V_L^2/(g cos theta) (expansion route)";
  if (!r.ok()) {
    r.problems.insert(r.problems.begin(),
                      "the rise fit z_cm - H/(2 phi) = a V_L^2/(g cos theta) failed");
    return r;
  }
  const double a = r.value("a"), va = r.cov("a", "a");
  r.warnings.push_back("K = " + fmt(km.value) + " +- " + fmt(km.stderr_) + " over " +
                       std::to_string(k.size()) + " runs, chi2/dof of one K = " +
                       fmt(km.chi2_dof) + "; a = " + fmt(a) + " +- " + fmt(std::sqrt(va)) +
                       " (chi2/dof " + fmt(r.chi2_dof) + ")");
  r.params = {{"K", km.value, km.stderr_, false},
              {"a", a, std::sqrt(va), false},
              {"phi", opt.phi, 0.0, true}};
  r.covariance = {km.stderr_ * km.stderr_, 0.0, 0.0, 0.0, va, 0.0, 0.0, 0.0, 0.0};
  return r;
}

// ---------------------------------------------------------------- everything
Closures fit_closures(const InputSet& in, const ClosureOptions& opt) {
  Closures c;
  c.skipped = in.skipped;
  if (!in.unsteady_included.empty()) {
    std::string list;
    for (const auto& p : in.unsteady_included) list += (list.empty() ? "" : ", ") + p;
    c.notes.push_back("runs NOT steady, used as quasi-steady data (--include-unsteady): " + list);
  }
  std::vector<SkippedInput> notes_skipped;

  // 1. friction: together and separately
  std::vector<FrictionPoint> pts = friction_points_from_runs(in.runs, c.skipped);
  pts.insert(pts.end(), in.friction_points.begin(), in.friction_points.end());
  if (pts.empty())
    throw InputError(
        "closures: no friction points (no steady run with mu_b/mu_w, no friction table)");
  c.friction = fit_friction(pts, opt.friction, "friction (basal + wall)");
  std::vector<FrictionPoint> basal, wall;
  for (const auto& p : pts) {
    if (p.boundary == Boundary::basal) basal.push_back(p);
    if (p.boundary == Boundary::wall) wall.push_back(p);
  }
  const std::size_t np = opt.friction.mu_sat ? 2 : 3;
  auto separate = [&](const std::vector<FrictionPoint>& v, const char* name,
                      std::optional<FitResult>& out) {
    if (v.size() > np) {
      FrictionOptions o = opt.friction;
      o.start.reset();
      out = fit_friction(v, o, std::string("friction (") + name + ")");
    } else {
      c.notes.push_back(std::string("friction (") + name + "): " + std::to_string(v.size()) +
                        " points, not enough for a separate fit");
    }
  };
  separate(basal, "basal", c.friction_basal);
  separate(wall, "wall", c.friction_wall);
  if (c.friction_basal && c.friction_wall && c.friction_basal->ok() && c.friction_wall->ok())
    c.collapse = collapse_test(*c.friction_basal, *c.friction_wall);

  // 2. scaling
  std::vector<ScalingPoint> sp = scaling_points_from_runs(in.runs, c.skipped);
  sp.insert(sp.end(), in.scaling_points.begin(), in.scaling_points.end());
  // V_L = H^alpha (a + b sin theta): at one holdup H^alpha only rescales a and b, so alpha is
  // not identifiable however many angles there are; say so instead of fitting a singular model.
  std::vector<double> holdups;
  for (const auto& p : sp)
    if (std::none_of(holdups.begin(), holdups.end(),
                     [&](double h) { return std::abs(h - p.holdup) <= 1e-9 * h; }))
      holdups.push_back(p.holdup);
  if (sp.size() > 3 && holdups.size() >= 2)
    c.scaling = fit_scaling(sp);
  else if (sp.size() > 3) {
    std::ostringstream h;
    h << holdups.front();
    c.notes.push_back("scaling: " + std::to_string(sp.size()) + " points at one holdup (H = " +
                      h.str() + "): alpha is not identifiable without a second holdup; not fitted");
  } else
    c.notes.push_back("scaling: " + std::to_string(sp.size()) +
                      " points, not enough for alpha, a, b");
  if (c.scaling && c.scaling->ok()) {
    c.alpha_used = c.scaling->value("alpha");
  } else {
    c.alpha_used = paper::alpha;
    std::ostringstream a;
    a << paper::alpha;
    c.notes.push_back("boundary velocities use the paper's alpha = " + a.str() +
                      " (no usable scaling fit)");
  }

  // 3. boundary velocities, slip; 4. wall load. Without data these are absent (noted).
  auto attempt = [&](const char* name, auto&& f, std::optional<FitResult>& out) {
    try {
      out = f();
    } catch (const InputError& e) {
      c.notes.push_back(std::string(name) + ": not fitted (" + e.what() + ")");
    }
  };
  attempt(
      "V_b relation",
      [&] { return fit_boundary_velocity(in.runs, Boundary::basal, c.alpha_used, notes_skipped); },
      c.boundary_basal);
  attempt(
      "V_w relation",
      [&] { return fit_boundary_velocity(in.runs, Boundary::wall, c.alpha_used, notes_skipped); },
      c.boundary_wall);
  if (opt.wall_velocity == "saturating")
    attempt(
        "V_w relation (froude_saturating)",
        [&] { return fit_wall_velocity_saturating(in.runs, notes_skipped, opt.friction.fit); },
        c.wall_velocity);
  else if (opt.wall_velocity != "linear")
    throw InputError("closures: wall velocity '" + opt.wall_velocity +
                     "' is not known; allowed: linear, saturating");
  attempt(
      "slip relation", [&] { return fit_slip(in.runs, opt.slip_min_fr, notes_skipped); }, c.slip);
  attempt(
      "wall load",
      [&] {
        if (opt.wall_load.route == "moment")
          return fit_wall_load_moment(in.runs, opt.wall_load, notes_skipped);
        if (opt.wall_load.route == "expansion")
          return fit_wall_load_expansion(in.runs, opt.wall_load, notes_skipped);
        return fit_wall_load(in.runs, opt.wall_load, notes_skipped);
      },
      c.wall_load);
  // 5. the transverse viscosity, through the basal closures the model will be run with: the
  // basal friction ([friction_basal] when written, else [friction]) and the V_b relation.
  const std::optional<FitResult>& fb =
      c.friction_basal && c.friction_basal->ok() ? c.friction_basal : c.friction;
  if (fb && fb->ok() && c.boundary_basal && c.boundary_basal->ok()) {
    const laws::BoundaryVelocity vb{c.boundary_basal->value("slope"),
                                    c.boundary_basal->value("intercept"), c.alpha_used};
    attempt(
        "transverse viscosity",
        [&] {
          return fit_transverse_viscosity(
              transverse_viscosity_points(in.runs, friction_law(*fb), vb, notes_skipped));
        },
        c.transverse_viscosity);
  } else {
    c.notes.push_back("transverse viscosity: not fitted (needs the basal friction and V_b fits)");
  }
  c.skipped.insert(c.skipped.end(), notes_skipped.begin(), notes_skipped.end());
  return c;
}

} // namespace chute::calibration
