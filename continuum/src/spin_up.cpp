#include "chute/continuum/spin_up.hpp"

#include <algorithm>
#include <cmath>

#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include "chute/common/error.hpp"
#include "chute/continuum/sundials.hpp"

namespace chute::continuum {
namespace {

struct Data {
  const LumpedModel* model;
  std::vector<double> levels; // f V*
};

int rhs(sunrealtype, N_Vector y, N_Vector ydot, void* data) {
  NV_Ith_S(ydot, 0) = static_cast<const Data*>(data)->model->rhs(NV_Ith_S(y, 0));
  return std::isfinite(NV_Ith_S(ydot, 0)) ? 0 : 1;
}

int jacobian(sunrealtype, N_Vector y, N_Vector, SUNMatrix j, void* data, N_Vector, N_Vector,
             N_Vector) {
  SM_ELEMENT_D(j, 0, 0) = static_cast<const Data*>(data)->model->rhs_dv(NV_Ith_S(y, 0));
  return 0;
}

int roots(sunrealtype, N_Vector y, sunrealtype* g, void* data) {
  const auto* d = static_cast<const Data*>(data);
  for (size_t k = 0; k < d->levels.size(); ++k) g[k] = NV_Ith_S(y, 0) - d->levels[k];
  return 0;
}

} // namespace

double first_crossing(const std::vector<double>& t, const std::vector<double>& v, double level) {
  for (size_t i = 0; i < std::min(t.size(), v.size()); ++i) {
    if (!(v[i] >= level)) continue;
    if (i == 0) return t[0];
    const double w = (level - v[i - 1]) / (v[i] - v[i - 1]);
    return t[i - 1] + w * (t[i] - t[i - 1]);
  }
  return kNaN;
}

SpinUp spin_up(const LumpedModel& model, const LumpedOptions& opt,
               const std::vector<double>& fractions, const std::vector<double>& sample_times) {
  for (double f : fractions)
    if (!(f > 0.0 && f < 1.0))
      throw InputError(out_of_range_message("spin-up fraction", json_number(f), "(0, 1)"));
  for (size_t i = 0; i < sample_times.size(); ++i)
    if (!(sample_times[i] >= 0.0) || (i && !(sample_times[i] > sample_times[i - 1])))
      throw InputError("spin-up sample times must be >= 0 and increasing (at index " +
                       std::to_string(i) + ": " + json_number(sample_times[i]) + ")");
  SpinUp s;
  s.fractions = fractions;
  s.t_reach.assign(fractions.size(), kNaN);
  LumpedOptions from_rest = opt;
  from_rest.start_velocity = 0.0;
  const LumpedIntegration eq = integrate_lumped(model, from_rest);
  s.status = eq.status;
  if (eq.status != Status::steady) return s;
  s.v_steady = eq.v;

  Data data{&model, {}};
  for (double f : fractions) data.levels.push_back(f * eq.v);
  sun::Context ctx;
  auto y = sun::make_vector(1, ctx, 0.0);
  auto a = sun::make_dense_matrix(1, ctx);
  auto ls = sun::make_dense_solver(y.get(), a.get(), ctx);
  sun::CvodeMem cv(ctx);
  void* mem = cv.get();
  cv.check(CVodeInit(mem, rhs, 0.0, y.get()), "CVodeInit");
  cv.check(CVodeSStolerances(mem, opt.rtol, opt.atol), "CVodeSStolerances");
  cv.check(CVodeSetUserData(mem, &data), "CVodeSetUserData");
  cv.check(CVodeSetLinearSolver(mem, ls.get(), a.get()), "CVodeSetLinearSolver");
  cv.check(CVodeSetJacFn(mem, jacobian), "CVodeSetJacFn");
  cv.check(CVodeSetMaxNumSteps(mem, opt.max_steps), "CVodeSetMaxNumSteps");
  if (!fractions.empty()) {
    cv.check(CVodeRootInit(mem, static_cast<int>(fractions.size()), roots), "CVodeRootInit");
    std::vector<int> up(fractions.size(), 1); // V rises through each level from rest
    cv.check(CVodeSetRootDirection(mem, up.data()), "CVodeSetRootDirection");
  }
  // Past the last level the flow approaches V* exponentially: the equilibrium time bounds it.
  const double t_last = std::max(sample_times.empty() ? 0.0 : sample_times.back(), eq.t);
  size_t next = 0;
  double t = 0.0;
  while (t < t_last) {
    const double tout = next < sample_times.size() ? sample_times[next] : t_last;
    if (tout <= t) { // a sample at t = 0 (or at a root time)
      s.t.push_back(tout);
      s.v.push_back(NV_Ith_S(y.get(), 0));
      ++next;
      continue;
    }
    const int flag = CVode(mem, tout, y.get(), &t, CV_NORMAL);
    cv.check(flag, "CVode");
    if (flag == CV_ROOT_RETURN) {
      std::vector<int> found(fractions.size(), 0);
      cv.check(CVodeGetRootInfo(mem, found.data()), "CVodeGetRootInfo");
      for (size_t k = 0; k < found.size(); ++k)
        if (found[k] && !std::isfinite(s.t_reach[k])) s.t_reach[k] = t;
      continue;
    }
    if (next < sample_times.size()) {
      s.t.push_back(t);
      s.v.push_back(NV_Ith_S(y.get(), 0));
      ++next;
    }
  }
  return s;
}

} // namespace chute::continuum
