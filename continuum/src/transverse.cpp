#include "chute/continuum/transverse.hpp"

#include <algorithm>
#include <cmath>
#include <sunlinsol/sunlinsol_band.h>
#include <sunmatrix/sunmatrix_band.h>

#include "chute/common/error.hpp"
#include "chute/continuum/lumped.hpp"
#include "chute/continuum/sundials.hpp"

namespace chute::continuum {

TransverseModel::TransverseModel(const Calibration& c, const Scene& scene, int cells,
                                 double friction_reg)
    : scene_(scene), cells_(cells), mu_b_(c.friction_basal), mu_w_(c.friction_wall),
      v_b_(c.basal_velocity), load_(c.wall_load), rheo_(c.rheology), stress_(c.transverse_stress) {
  validate(scene);
  if (!scene.has_walls())
    throw InputError("width = periodic: the transverse model needs side walls (give --width W, "
                     "or use --model lumped)");
  if (cells < 2 || cells > 100000)
    throw InputError(out_of_range_message("cells", std::to_string(cells), "[2, 100000]"));
  if (!(friction_reg > 0.0))
    throw InputError(out_of_range_message("friction_reg", json_number(friction_reg), "> 0"));
  const double h = scene.holdup;
  dy_ = scene.width / cells;
  cos_ = std::cos(scene.theta);
  sin_ = std::sin(scene.theta);
  sqrt_hc_ = std::sqrt(h * cos_);
  pi_ = cos_ * h * h / (2.0 * load_.phi); // depth-integrated pressure, column of height H/phi
  sqrt_p_ = std::sqrt(0.5 * cos_ * h);    // sqrt of the depth-averaged pressure
  u_r_ = friction_reg;
  gain_b_ = v_b_.d_dv(h);
  visc_dense_ = stress_.a * h * sqrt_hc_;
  visc_kinetic_ = stress_.b * h;
}

double TransverseModel::friction_sign(double u) const noexcept {
  return u / std::sqrt(u * u + u_r_ * u_r_);
}
double TransverseModel::friction_sign_du(double u) const noexcept {
  const double q = u * u + u_r_ * u_r_;
  return u_r_ * u_r_ / (q * std::sqrt(q));
}
double TransverseModel::basal_velocity(double u) const noexcept {
  return gain_b_ * u + v_b_.intercept; // BoundaryVelocity applied locally (paper eq. vbw_eq)
}
double TransverseModel::basal_friction(double u) const noexcept {
  // The closure is written for V >= 0; for u < 0 the friction is mirrored (it opposes motion).
  return mu_b_(basal_velocity(std::abs(u)) / sqrt_hc_) * friction_sign(u);
}
double TransverseModel::basal_source(double u) const noexcept {
  return scene_.holdup * (sin_ - cos_ * basal_friction(u));
}
double TransverseModel::basal_source_du(double u) const noexcept {
  const double au = std::abs(u);
  const double fr = basal_velocity(au) / sqrt_hc_;
  const double dmu = fr >= 0.0 ? mu_b_.d_dfr(fr) * gain_b_ / sqrt_hc_ : 0.0;
  const double r = friction_sign(u);
  // d/du [mu(|u|) r(u)] = mu' sign(u) r + mu r' ; sign(u) r = |r|
  return -scene_.holdup * cos_ * (dmu * std::abs(r) + mu_b_(fr) * friction_sign_du(u));
}
// Viscous form: eta = H D (a sqrt(g H cos) + b |u|), |u| smoothed by u_r so that eta is
// differentiable at u = 0 (docs/continuum.md, "Transverse model").
double TransverseModel::shear_stress(double s, double u) const noexcept {
  if (stress_.form == TransverseStress::Form::viscous)
    return (visc_dense_ + visc_kinetic_ * std::sqrt(u * u + u_r_ * u_r_)) * s;
  const double eps = rheo_.shear_rate_reg;
  const double se = std::sqrt(s * s + eps * eps);
  return pi_ * rheo_.mu(se / sqrt_p_) * s / se; // regularised mu(I) (docs/continuum.md)
}
double TransverseModel::shear_stress_ds(double s, double u) const noexcept {
  if (stress_.form == TransverseStress::Form::viscous)
    return visc_dense_ + visc_kinetic_ * std::sqrt(u * u + u_r_ * u_r_);
  const double eps = rheo_.shear_rate_reg;
  const double q = s * s + eps * eps, se = std::sqrt(q);
  const double i = se / sqrt_p_;
  return pi_ * (rheo_.d_di(i) / sqrt_p_ * s * s / q + rheo_.mu(i) * eps * eps / (q * se));
}
double TransverseModel::shear_stress_du(double s, double u) const noexcept {
  if (stress_.form == TransverseStress::Form::viscous)
    return visc_kinetic_ * u / std::sqrt(u * u + u_r_ * u_r_) * s;
  return 0.0;
}
double TransverseModel::wall_friction(double u) const noexcept {
  return mu_w_(std::abs(u) / sqrt_hc_) * friction_sign(u); // paper sec. 6, V_w = u(wall)
}
double TransverseModel::wall_normal_force(double lam) const noexcept {
  return 0.5 * lam * scene_.holdup * scene_.width * cos_;
}
double TransverseModel::wall_stress_du(double u, double lam) const noexcept {
  const double fr = std::abs(u) / sqrt_hc_;
  const double r = friction_sign(u);
  return wall_normal_force(lam) *
         (mu_w_.d_dfr(fr) / sqrt_hc_ * std::abs(r) + mu_w_(fr) * friction_sign_du(u));
}
double TransverseModel::lambda(double mean_u) const noexcept {
  const double fr = std::max(mean_u, 0.0) / sqrt_hc_;
  return load_.c1 == 0.0 ? load_.hydrostatic(scene_.holdup, scene_.width) * load_.c0
                         : load_(scene_.holdup, scene_.width, fr);
}
double TransverseModel::mean(const double* u) const noexcept {
  double s = 0.0;
  for (int i = 0; i <= cells_; ++i) s += weight(i) * u[i];
  return s / scene_.width;
}

void TransverseModel::rhs(double t, const double* u, double* f) const noexcept {
  const int n = cells_;
  const double lam = lambda(mean(u));
  const double h = scene_.holdup;
  // f_i <- w_i (basal + source) + T_{i+1/2} - T_{i-1/2}, then / (w_i H).
  double t_left = wall_stress(u[0], lam) + (forcing_.left ? forcing_.left(t) : 0.0);
  for (int i = 0; i <= n; ++i) {
    const double t_right =
        i < n ? shear_stress((u[i + 1] - u[i]) / dy_, 0.5 * (u[i] + u[i + 1]))
              : -wall_stress(u[n], lam) + (forcing_.right ? forcing_.right(t) : 0.0);
    double src = basal_source(u[i]);
    if (forcing_.source) src += forcing_.source(t, y(i));
    f[i] = (weight(i) * src + t_right - t_left) / (weight(i) * h);
    t_left = t_right;
  }
}

void TransverseModel::jacobian(const double* u, double* lower, double* diag,
                               double* upper) const noexcept {
  const int n = cells_;
  const double lam = lambda(mean(u));
  const double h = scene_.holdup;
  // Face i+1/2: T(s, u_f), s = (u_{i+1} - u_i) / dy, u_f = (u_i + u_{i+1}) / 2, so
  // dT/du_{i+1} = g + k and dT/du_i = -g + k with g = T_s / dy, k = T_u / 2.
  double g_left = 0.0, k_left = 0.0;
  for (int i = 0; i <= n; ++i) {
    double g_right = 0.0, k_right = 0.0;
    if (i < n) {
      const double s = (u[i + 1] - u[i]) / dy_, uf = 0.5 * (u[i] + u[i + 1]);
      g_right = shear_stress_ds(s, uf) / dy_;
      k_right = 0.5 * shear_stress_du(s, uf);
    }
    double d = weight(i) * basal_source_du(u[i]) - g_right + k_right - g_left - k_left;
    if (i == 0) d -= wall_stress_du(u[0], lam);
    if (i == n) d -= wall_stress_du(u[n], lam);
    const double scale = 1.0 / (weight(i) * h);
    diag[i] = d * scale;
    lower[i] = i > 0 ? (g_left - k_left) * scale : 0.0;
    upper[i] = i < n ? (g_right + k_right) * scale : 0.0;
    g_left = g_right;
    k_left = k_right;
  }
}

// ---- CVODE with a band matrix -----------------------------------------------------------------
struct TransverseIntegrator::Impl {
  const TransverseModel* model;
  std::vector<double> lower, diag, upper;
  sun::Context ctx; // declared first: destroyed last
  sun::NVector y;
  sun::Matrix a;
  sun::LinearSolver ls;
  std::unique_ptr<sun::CvodeMem> cv;
  double t = 0.0;
};

namespace {
int tr_rhs(sunrealtype t, N_Vector y, N_Vector ydot, void* data) {
  const auto* impl = static_cast<TransverseIntegrator::Impl*>(data);
  const double* u = N_VGetArrayPointer(y);
  double* f = N_VGetArrayPointer(ydot);
  impl->model->rhs(t, u, f);
  const long n = N_VGetLength(ydot);
  for (long i = 0; i < n; ++i)
    if (!std::isfinite(f[i])) return 1; // recoverable: CVODE retries with a smaller step
  return 0;
}
int tr_jac(sunrealtype, N_Vector y, N_Vector, SUNMatrix j, void* data, N_Vector, N_Vector,
           N_Vector) {
  auto* impl = static_cast<TransverseIntegrator::Impl*>(data);
  impl->model->jacobian(N_VGetArrayPointer(y), impl->lower.data(), impl->diag.data(),
                        impl->upper.data());
  const long n = impl->model->nodes();
  SUNMatZero(j);
  for (long i = 0; i < n; ++i) {
    SM_ELEMENT_B(j, i, i) = impl->diag[i];
    if (i > 0) SM_ELEMENT_B(j, i, i - 1) = impl->lower[i];
    if (i + 1 < n) SM_ELEMENT_B(j, i, i + 1) = impl->upper[i];
  }
  return 0;
}
} // namespace

TransverseIntegrator::TransverseIntegrator(const TransverseModel& model,
                                           const std::vector<double>& u0, double rtol, double atol,
                                           long max_steps)
    : impl_(std::make_unique<Impl>()) {
  const long n = model.nodes();
  if (static_cast<long>(u0.size()) != n)
    throw InputError("transverse initial state has " + std::to_string(u0.size()) +
                     " values; the grid has " + std::to_string(n) + " nodes");
  Impl& m = *impl_;
  m.model = &model;
  m.lower.resize(n);
  m.diag.resize(n);
  m.upper.resize(n);
  m.y = sun::make_vector(n, m.ctx);
  std::copy(u0.begin(), u0.end(), N_VGetArrayPointer(m.y.get()));
  m.a = sun::make_band_matrix(n, 1, 1, m.ctx);
  m.ls = sun::make_band_solver(m.y.get(), m.a.get(), m.ctx);
  m.cv = std::make_unique<sun::CvodeMem>(m.ctx);
  void* mem = m.cv->get();
  m.cv->check(CVodeInit(mem, tr_rhs, 0.0, m.y.get()), "CVodeInit");
  m.cv->check(CVodeSStolerances(mem, rtol, atol), "CVodeSStolerances");
  m.cv->check(CVodeSetUserData(mem, &m), "CVodeSetUserData");
  m.cv->check(CVodeSetLinearSolver(mem, m.ls.get(), m.a.get()), "CVodeSetLinearSolver");
  m.cv->check(CVodeSetJacFn(mem, tr_jac), "CVodeSetJacFn");
  m.cv->check(CVodeSetMaxNumSteps(mem, max_steps), "CVodeSetMaxNumSteps");
  // A fresh Jacobian and LU every step: the regularised stress changes slope over a shear-rate
  // range eps, so a lagged Jacobian stalls Newton in plugs (measured: CV_TOO_MUCH_WORK at 35 deg
  // with the default reuse of 20 steps; ~350 steps with a fresh one). The band LU is O(N).
  m.cv->check(CVodeSetJacEvalFrequency(mem, 1), "CVodeSetJacEvalFrequency");
  m.cv->check(CVodeSetLSetupFrequency(mem, 1), "CVodeSetLSetupFrequency");
}

TransverseIntegrator::~TransverseIntegrator() {
  // CVODE memory goes before the vectors, matrix and solver it uses, the context last.
  if (impl_) impl_->cv.reset();
}

double TransverseIntegrator::advance(double tout) {
  double t = impl_->t;
  impl_->cv->check(CVode(impl_->cv->get(), tout, impl_->y.get(), &t, CV_NORMAL), "CVode");
  impl_->t = t;
  return t;
}
std::vector<double> TransverseIntegrator::state() const {
  const double* u = N_VGetArrayPointer(impl_->y.get());
  return {u, u + impl_->model->nodes()};
}
long TransverseIntegrator::steps() const {
  long s = 0;
  CVodeGetNumSteps(impl_->cv->get(), &s);
  return s;
}

Prediction predict_transverse(const Calibration& calib, const Scene& scene,
                              const TransverseOptions& opt, const LumpedOptions& lumped_opt) {
  validate(scene);
  if (scene.theta < 0.0) {
    Scene mirrored = scene;
    mirrored.theta = -scene.theta;
    return mirror_negative_angle(predict_transverse(calib, mirrored, opt, lumped_opt), scene);
  }
  const TransverseModel model(calib, scene, opt.cells, opt.friction_reg);
  Prediction p;
  p.model = "transverse";
  p.scene = scene;
  p.notes = calib.notes;
  const int n = model.nodes();

  // Start from the lumped steady state when there is one (much shorter transient); else rest.
  std::vector<double> u(n, 0.0);
  if (opt.start_from_lumped) {
    const Prediction l = predict_lumped(calib, scene, lumped_opt);
    if (l.status == Status::steady) {
      std::fill(u.begin(), u.end(), l.V_L);
      p.notes.emplace_back("transverse: started from the lumped steady state V_L = " +
                           json_number(l.V_L));
    } else {
      p.notes.emplace_back("transverse: started from rest (the lumped model is " +
                           std::string(to_string(l.status)) + ")");
    }
  } else {
    p.notes.emplace_back("transverse: started from rest");
  }

  TransverseIntegrator integ(model, u, opt.rtol, opt.atol, opt.max_steps);
  const double v_cap = opt.froude_cap * model.froude_scale();
  // Creep of the regularised rheology (shear rates <= eps across the width) is not flow.
  const double creep = calib.transverse_stress.form == TransverseStress::Form::mu_i
                           ? calib.rheology.shear_rate_reg * scene.width
                           : 0.0;
  const double v_stop = std::max(opt.stop_velocity, creep);
  std::vector<double> f(n), lower(n), diag(n), upper(n), cp(n);
  Status status = Status::steady;
  bool done = false, held_before = false;
  double t = 0.0;
  for (double tout = 1.0; tout < 1e30 && !done; tout *= 2.0) {
    t = integ.advance(tout);
    u = integ.state();
    for (double v : u)
      if (!std::isfinite(v))
        throw RunError("transverse model: non-finite velocity at t = " + json_number(t));
    const double mean_u = model.mean(u.data());
    if (mean_u > v_cap) {
      status = Status::runaway;
      break;
    }
    // Steady: the Newton distance to the equilibrium, |J^-1 f| (tridiagonal solve), is within
    // 10 rtol, twice in a row. A residual test |f| alone fails on stiff grids, where CVODE's
    // tolerance-sized error times the stiff Jacobian is not small.
    model.rhs(t, u.data(), f.data());
    model.jacobian(u.data(), lower.data(), diag.data(), upper.data());
    double dist = 0.0, umax = 0.0;
    bool solvable = true;
    for (int i = 0; i < n && solvable; ++i) { // Thomas algorithm, J d = f
      const double den = diag[i] - (i > 0 ? lower[i] * cp[i - 1] : 0.0);
      if (den == 0.0 || !std::isfinite(den)) solvable = false;
      cp[i] = i + 1 < n ? upper[i] / den : 0.0;
      f[i] = (f[i] - (i > 0 ? lower[i] * f[i - 1] : 0.0)) / den;
    }
    for (int i = n - 2; i >= 0 && solvable; --i) f[i] -= cp[i] * f[i + 1];
    for (int i = 0; i < n; ++i) {
      dist = std::max(dist, std::abs(f[i]));
      umax = std::max(umax, std::abs(u[i]));
    }
    const bool held = solvable && dist <= 10.0 * opt.rtol * (umax + opt.stop_velocity);
    if (held && held_before) {
      status = umax < v_stop ? Status::arrested : Status::steady;
      done = true;
    }
    held_before = held;
  }
  if (!done && status != Status::runaway)
    throw RunError("transverse model: no steady state, arrest or runaway by t = " + json_number(t));
  p.status = status;
  p.t_end = t;
  p.steps = integ.steps();

  const double sqrt_hc = model.froude_scale();
  const double mean_u = model.mean(u.data());
  const double lam = model.lambda(mean_u);
  p.lambda = lam;
  if (status == Status::runaway) {
    p.limiting_angle = limiting_angle(calib, scene, lumped_opt.froude_cap);
    p.notes.emplace_back("limiting_angle_deg is the lumped model's");
    return p;
  }
  // Width averages: V_b and the effective basal friction (total drag / total normal load).
  double vb = 0.0, mub = 0.0;
  for (int i = 0; i < n; ++i) {
    vb += model.weight(i) * model.basal_velocity(u[i]);
    mub += model.weight(i) * model.basal_friction(u[i]);
  }
  vb /= scene.width;
  mub /= scene.width;
  p.V_L = mean_u;
  p.V_b = vb;
  p.Fr_b = vb / sqrt_hc;
  p.mu_b = mub;
  p.V_w = 0.5 * (u[0] + u[n - 1]);
  p.Fr_w = p.V_w / sqrt_hc;
  p.mu_w = 0.5 * (model.wall_friction(u[0]) + model.wall_friction(u[n - 1]));
  p.balance_residual = std::tan(scene.theta) - p.mu_b - p.mu_w * p.lambda;
  p.y.resize(n);
  for (int i = 0; i < n; ++i) p.y[i] = model.y(i);
  p.vx_y = u;
  if (status == Status::arrested) {
    p.notes.emplace_back("arrested: max u below " + json_number(v_stop) +
                         (creep > 0.0 ? " (creep of the regularised rheology, eps W)" : ""));
    p.mu_b = p.mu_w = kNaN;
  }
  return p;
}

} // namespace chute::continuum
