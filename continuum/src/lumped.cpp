#include "chute/continuum/lumped.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include "chute/common/error.hpp"
#include "chute/continuum/sundials.hpp"

namespace chute::continuum {

const char* to_string(Status s) noexcept {
  switch (s) {
  case Status::steady:
    return "steady";
  case Status::runaway:
    return "runaway";
  case Status::arrested:
    return "arrested";
  }
  return "unknown";
}

void validate(const Scene& s) {
  auto num = [](double v) {
    std::ostringstream os;
    os << v;
    return os.str();
  };
  if (!(s.holdup > 0.0 && s.holdup <= 1e6))
    throw InputError(out_of_range_message("holdup", num(s.holdup), "(0, 1e6] (in D)"));
  if (!(std::abs(s.theta) < kPi / 2))
    throw InputError(out_of_range_message("angle_deg", num(deg(s.theta)), "(-90, 90) deg"));
  if (!std::isnan(s.width) && !(s.width > 0.0 && s.width <= 1e7))
    throw InputError(out_of_range_message("width", num(s.width), "(0, 1e7] (in D) or periodic"));
}

LumpedModel::LumpedModel(const Calibration& c, const Scene& scene)
    : scene_(scene), cos_(std::cos(scene.theta)), tan_(std::tan(scene.theta)),
      sqrt_hc_(std::sqrt(scene.holdup * std::cos(scene.theta))), mu_b_(c.friction_basal),
      v_b_(c.basal_velocity) {
  validate(scene);
  // Only the effects the scene calls for: a periodic width builds no wall terms at all.
  if (scene.has_walls())
    walls_ = WallTerms{c.friction_wall, c.wall_velocity, c.wall_load,
                       c.wall_velocity.linear.d_dv(scene.holdup)};
}

// The wall-velocity form was chosen when the file was read; one branch per evaluation.
double LumpedModel::wall_froude(double v) const noexcept {
  const WallTerms& w = *walls_;
  if (w.v_w.form == chute::laws::WallVelocity::Form::froude_saturating)
    return w.v_w.saturating.froude(v / sqrt_hc_); // docs/calibration.md eq. (V1)
  return (w.gain_w * v + w.v_w.linear.intercept) / sqrt_hc_;
}
double LumpedModel::wall_froude_dv(double v) const noexcept {
  const WallTerms& w = *walls_;
  if (w.v_w.form == chute::laws::WallVelocity::Form::froude_saturating)
    return w.v_w.saturating.d_dfr(v / sqrt_hc_) / sqrt_hc_;
  return w.gain_w / sqrt_hc_;
}

namespace {
// V_boundary = (slope / H^alpha) V + intercept: BoundaryVelocity's law with the H^alpha factor
// evaluated once (d_dv(H) = slope / H^alpha), since it is constant along a prediction.
inline double boundary(const chute::laws::BoundaryVelocity& b, double gain, double v) noexcept {
  return gain * v + b.intercept;
}
// lambda = WallLoad(H, W, Fr); the hydrostatic form (c1 = 0) skips the pow.
inline double wall_load(const chute::laws::WallLoad& l, double h, double w, double fr) noexcept {
  return l.c1 == 0.0 ? l.hydrostatic(h, w) * l.c0 : l(h, w, fr);
}
} // namespace

double LumpedModel::friction(double v) const noexcept {
  const double h = scene_.holdup;
  const double fr_b = boundary(v_b_, v_b_.d_dv(h), v) / sqrt_hc_;
  double f = mu_b_(fr_b); // paper sec. 6, eq. (fit), Fr -> 0 safe
  if (walls_) {
    const double fr_w = wall_froude(v);
    f += walls_->mu_w(fr_w) * wall_load(walls_->load, h, scene_.width, v / sqrt_hc_);
  }
  return f;
}

double LumpedModel::friction_dv(double v) const noexcept {
  const double h = scene_.holdup;
  const double gb = v_b_.d_dv(h);
  const double fr_b = boundary(v_b_, gb, v) / sqrt_hc_;
  // mu(Fr) is flat for Fr < 0 (clamped at mu_min), so its slope there is zero.
  double d = fr_b >= 0.0 ? mu_b_.d_dfr(fr_b) * gb / sqrt_hc_ : 0.0;
  if (walls_) {
    const double fr_w = wall_froude(v);
    const double fr = v / sqrt_hc_;
    const double lam = wall_load(walls_->load, h, scene_.width, fr);
    const double dmu = fr_w >= 0.0 ? walls_->mu_w.d_dfr(fr_w) * wall_froude_dv(v) : 0.0;
    const double dlam =
        walls_->load.c1 == 0.0 ? 0.0 : walls_->load.d_dfr(h, scene_.width, fr) / sqrt_hc_;
    d += dmu * lam + walls_->mu_w(fr_w) * dlam;
  }
  return d;
}

LumpedState LumpedModel::state(double v) const noexcept {
  const double h = scene_.holdup;
  LumpedState s{};
  s.V_L = v;
  s.Fr_L = v / sqrt_hc_;
  s.V_b = boundary(v_b_, v_b_.d_dv(h), v);
  s.Fr_b = s.V_b / sqrt_hc_;
  s.mu_b = mu_b_(s.Fr_b);
  if (walls_) {
    s.Fr_w = wall_froude(v);
    s.V_w = s.Fr_w * sqrt_hc_;
    s.mu_w = walls_->mu_w(s.Fr_w);
    s.lambda = wall_load(walls_->load, h, scene_.width, s.Fr_L);
  } else {
    s.V_w = s.Fr_w = s.mu_w = kNaN;
    s.lambda = 0.0;
  }
  return s;
}

BalanceScan scan_balance(const LumpedModel& m, double froude_cap) noexcept {
  // From rest upward: the first sign change of r(V) from + to - is the state a flow started from
  // rest settles in (dV/dt = cos(theta) r(V) > 0 below it). Log-spaced in Fr, 20 per decade.
  const double s = m.froude_scale();
  double v_prev = 0.0;
  if (m.balance(0.0) <= 0.0) return {Status::arrested, 0.0, 0.0};
  const double step = std::pow(10.0, 1.0 / 20.0), v_cap = s * froude_cap;
  for (double v = s * 1e-6;; v = std::min(v * step, v_cap)) {
    if (m.balance(v) <= 0.0) return {Status::steady, v_prev, v};
    if (v >= v_cap) break;
    v_prev = v;
  }
  return {Status::runaway, v_prev, v_prev};
}

double limiting_angle(const Calibration& calib, Scene scene, double froude_cap) {
  auto runaway = [&](double theta) {
    scene.theta = theta;
    return scan_balance(LumpedModel(calib, scene), froude_cap).status == Status::runaway;
  };
  double lo = 0.0, hi = rad(89.9);
  if (!runaway(hi)) return kNaN;
  if (runaway(lo)) return lo;
  while (hi - lo > 1e-9) { // rad
    const double mid = 0.5 * (lo + hi);
    (runaway(mid) ? hi : lo) = mid;
  }
  return hi;
}

// ---- KINSOL: the algebraic balance r(V) = 0 -------------------------------------------------
namespace {

int kin_residual(N_Vector u, N_Vector f, void* data) {
  const auto* m = static_cast<const LumpedModel*>(data);
  const double v = NV_Ith_S(u, 0);
  NV_Ith_S(f, 0) = m->balance(v);
  return std::isfinite(NV_Ith_S(f, 0)) ? 0 : 1;
}

int kin_jacobian(N_Vector u, N_Vector, SUNMatrix j, void* data, N_Vector, N_Vector) {
  const auto* m = static_cast<const LumpedModel*>(data);
  SM_ELEMENT_D(j, 0, 0) = -m->friction_dv(NV_Ith_S(u, 0));
  return 0;
}

// CVODE passes one user_data to every callback: the model and the runaway cap.
struct CvData {
  const LumpedModel* model;
  double v_cap;
};

int cv_rhs(sunrealtype, N_Vector y, N_Vector ydot, void* data) {
  const auto* m = static_cast<const CvData*>(data)->model;
  NV_Ith_S(ydot, 0) = m->rhs(NV_Ith_S(y, 0));
  return std::isfinite(NV_Ith_S(ydot, 0)) ? 0 : 1; // > 0: recoverable, CVODE retries smaller
}

int cv_jacobian(sunrealtype, N_Vector y, N_Vector, SUNMatrix j, void* data, N_Vector, N_Vector,
                N_Vector) {
  const auto* m = static_cast<const CvData*>(data)->model;
  SM_ELEMENT_D(j, 0, 0) = m->rhs_dv(NV_Ith_S(y, 0));
  return 0;
}

int cv_roots(sunrealtype, N_Vector y, sunrealtype* g, void* data) {
  const auto* r = static_cast<const CvData*>(data);
  g[0] = NV_Ith_S(y, 0);            // arrest: V reaches 0
  g[1] = r->v_cap - NV_Ith_S(y, 0); // runaway: Fr_L reaches the cap
  return 0;
}

} // namespace

double solve_balance_kinsol(const LumpedModel& model, double v0) {
  sun::Context ctx;
  auto u = sun::make_vector(1, ctx, std::max(v0, 0.0));
  auto scale = sun::make_vector(1, ctx, 1.0 / std::max(std::abs(v0), 1.0));
  auto fscale = sun::make_vector(1, ctx, 1.0);
  auto constraints = sun::make_vector(1, ctx, 1.0); // V >= 0
  auto a = sun::make_dense_matrix(1, ctx);
  auto ls = sun::make_dense_solver(u.get(), a.get(), ctx);
  sun::KinsolMem kin(ctx);
  kin.check(KINInit(kin.get(), kin_residual, u.get()), "KINInit");
  kin.check(KINSetUserData(kin.get(), const_cast<LumpedModel*>(&model)), "KINSetUserData");
  kin.check(KINSetLinearSolver(kin.get(), ls.get(), a.get()), "KINSetLinearSolver");
  kin.check(KINSetJacFn(kin.get(), kin_jacobian), "KINSetJacFn");
  kin.check(KINSetConstraints(kin.get(), constraints.get()), "KINSetConstraints");
  kin.check(KINSetFuncNormTol(kin.get(), 1e-14), "KINSetFuncNormTol");
  kin.check(KINSetScaledStepTol(kin.get(), 1e-15), "KINSetScaledStepTol");
  kin.check(KINSetMaxSetupCalls(kin.get(), 1), "KINSetMaxSetupCalls"); // exact Newton
  kin.check(KINSetNumMaxIters(kin.get(), 200), "KINSetNumMaxIters");
  const int flag = KINSol(kin.get(), u.get(), KIN_LINESEARCH, scale.get(), fscale.get());
  kin.check(flag, "KINSol");
  const double v = NV_Ith_S(u.get(), 0);
  // KIN_STEP_LT_STPTOL (flag 2) may stop short of a root: accept only a true root.
  if (!(std::abs(model.balance(v)) <= 1e-10))
    throw RunError("KINSol returned " + sun::kinsol_flag_name(flag) +
                   " but the balance residual is " + json_number(model.balance(v)));
  return v;
}

LumpedIntegration integrate_lumped(const LumpedModel& model, const LumpedOptions& opt) {
  const double v_cap = opt.froude_cap * model.froude_scale();
  if (opt.start_velocity <= 0.0 && model.balance(0.0) <= 0.0)
    return {Status::arrested, 0.0, 0.0, 0}; // at rest and friction holds: nothing to integrate
  sun::Context ctx;
  auto y = sun::make_vector(1, ctx, std::max(opt.start_velocity, 0.0));
  auto a = sun::make_dense_matrix(1, ctx);
  auto ls = sun::make_dense_solver(y.get(), a.get(), ctx);
  sun::CvodeMem cv(ctx);
  CvData data{&model, v_cap};
  void* mem = cv.get();
  cv.check(CVodeInit(mem, cv_rhs, 0.0, y.get()), "CVodeInit");
  cv.check(CVodeSStolerances(mem, opt.rtol, opt.atol), "CVodeSStolerances");
  cv.check(CVodeSetUserData(mem, &data), "CVodeSetUserData");
  cv.check(CVodeSetLinearSolver(mem, ls.get(), a.get()), "CVodeSetLinearSolver");
  cv.check(CVodeSetJacFn(mem, cv_jacobian), "CVodeSetJacFn");
  cv.check(CVodeSetMaxNumSteps(mem, opt.max_steps), "CVodeSetMaxNumSteps");
  cv.check(CVodeRootInit(mem, 2, cv_roots), "CVodeRootInit");
  int dir[2] = {-1, -1};
  cv.check(CVodeSetRootDirection(mem, dir), "CVodeSetRootDirection");
  cv.check(CVodeSetNoInactiveRootWarn(mem), "CVodeSetNoInactiveRootWarn");

  double t = 0.0;
  long steps = 0;
  for (double tout = 1.0; tout < 1e30; tout *= 2.0) {
    const int flag = CVode(mem, tout, y.get(), &t, CV_NORMAL);
    cv.check(flag, "CVode");
    CVodeGetNumSteps(mem, &steps);
    const double v = NV_Ith_S(y.get(), 0);
    if (flag == CV_ROOT_RETURN) {
      int found[2] = {0, 0};
      cv.check(CVodeGetRootInfo(mem, found), "CVodeGetRootInfo");
      if (found[0]) return {Status::arrested, 0.0, t, steps};
      if (found[1]) return {Status::runaway, v, t, steps};
    }
    // Equilibrium: the Newton distance to the root is within the integration tolerance.
    const double r = model.balance(v), dr = -model.friction_dv(v);
    if (dr != 0.0 && std::abs(r / dr) <= opt.rtol * std::abs(v) + opt.atol)
      return {Status::steady, v, t, steps};
  }
  throw RunError("CVode: no equilibrium, arrest or runaway by t = 1e30 (steps " +
                 std::to_string(steps) + ")");
}

Prediction mirror_negative_angle(Prediction p, const Scene& scene) {
  // theta < 0 is the same chute tilted the other way: the flow runs towards -x. The closures
  // are written for V >= 0, so the model solves |theta| and flips the velocities (not mu, lambda).
  p.scene = scene;
  for (double* v : {&p.V_L, &p.V_b, &p.V_w, &p.Fr_b, &p.Fr_w, &p.V_L_cvode, &p.V_L_kinsol})
    if (*v != 0.0) *v = -*v;
  for (auto& u : p.vx_y) u = -u;
  p.balance_residual = -p.balance_residual;
  if (std::isfinite(p.limiting_angle)) p.limiting_angle = -p.limiting_angle;
  p.notes.emplace_back("theta < 0: solved at |theta| by symmetry; the flow runs towards -x");
  return p;
}

Prediction predict_lumped(const Calibration& calib, const Scene& scene, const LumpedOptions& opt) {
  validate(scene);
  if (scene.theta < 0.0) {
    Scene mirrored = scene;
    mirrored.theta = -scene.theta;
    return mirror_negative_angle(predict_lumped(calib, mirrored, opt), scene);
  }
  const LumpedModel model(calib, scene);
  Prediction p;
  p.model = "lumped";
  p.scene = scene;
  p.notes = calib.notes;
  if (!scene.has_walls()) p.notes.emplace_back("width periodic: no side walls, wall terms dropped");

  const BalanceScan scan = scan_balance(model, opt.froude_cap);
  const LumpedIntegration run = integrate_lumped(model, opt);
  p.t_end = run.t;
  p.steps = run.steps;
  p.status = run.status;
  if (run.status != scan.status) {
    if (opt.start_velocity <= 0.0)
      throw RunError(std::string("lumped model: CVODE from rest ends ") + to_string(run.status) +
                     " but the algebraic balance says " + to_string(scan.status));
    p.notes.emplace_back("started at V_L = " + json_number(opt.start_velocity) +
                         ": the flow settles in another state than one started from rest");
  }

  if (p.status == Status::steady) {
    p.V_L_cvode = run.v;
    double guess = run.v;
    if (scan.status == Status::steady && !(run.v > scan.v_hi || run.v < scan.v_lo)) {
      // An independent starting point for KINSOL: the scan bracket, bisected to 1e-3.
      double lo = scan.v_lo, hi = scan.v_hi;
      while (hi - lo > 1e-3 * hi) {
        const double mid = 0.5 * (lo + hi);
        (model.balance(mid) > 0.0 ? lo : hi) = mid;
      }
      guess = 0.5 * (lo + hi);
    }
    p.V_L_kinsol = solve_balance_kinsol(model, guess);
    if (std::abs(p.V_L_kinsol - p.V_L_cvode) > 1e3 * opt.rtol * p.V_L_kinsol + 1e3 * opt.atol)
      throw RunError("lumped model: CVODE steady V_L = " + json_number(p.V_L_cvode) +
                     " and KINSOL V_L = " + json_number(p.V_L_kinsol) + " disagree");
    const LumpedState s = model.state(p.V_L_kinsol);
    p.V_L = s.V_L;
    p.V_b = s.V_b;
    p.V_w = s.V_w;
    p.Fr_b = s.Fr_b;
    p.Fr_w = s.Fr_w;
    p.mu_b = s.mu_b;
    p.mu_w = s.mu_w;
    p.lambda = s.lambda;
    p.balance_residual = model.balance(p.V_L);
    p.relaxation_time = 1.0 / std::abs(model.rhs_dv(p.V_L));
  } else if (p.status == Status::arrested) {
    const LumpedState s = model.state(0.0);
    p.V_L = p.V_b = 0.0;
    p.Fr_b = 0.0;
    p.lambda = s.lambda;
    if (model.has_walls()) p.V_w = p.Fr_w = 0.0;
    p.notes.emplace_back("arrested: tan(theta) below the friction at rest (" +
                         json_number(model.friction(0.0)) + ")");
  } else {
    if (opt.find_limiting_angle) p.limiting_angle = limiting_angle(calib, scene, opt.froude_cap);
    p.lambda = model.state(0.0).lambda;
  }
  return p;
}

} // namespace chute::continuum
