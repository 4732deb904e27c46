#include "chute/continuum/sundials.hpp"

#include <cstdlib>
#include <sunlinsol/sunlinsol_band.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_band.h>
#include <sunmatrix/sunmatrix_dense.h>

#include "chute/common/error.hpp"

namespace chute::continuum::sun {
namespace {

// SUNDIALS' error handlers print to stderr by default; we keep the message and report it in the
// exception instead, so a failed prediction says why in one place.
void keep_cvode_message(int, const char* module, const char* function, char* msg, void* data) {
  static_cast<ErrorLog*>(data)->last = std::string(module) + "::" + function + ": " + msg;
}
void keep_kinsol_message(int, const char* module, const char* function, char* msg, void* data) {
  static_cast<ErrorLog*>(data)->last = std::string(module) + "::" + function + ": " + msg;
}

std::string take(char* s) {
  std::string out = s ? s : "UNKNOWN_FLAG";
  std::free(s);
  return out;
}

} // namespace

Context::Context() {
  if (SUNContext_Create(nullptr, &ctx_) != 0 || !ctx_) throw RunError("SUNContext_Create failed");
}
Context::~Context() {
  if (ctx_) SUNContext_Free(&ctx_);
}

NVector make_vector(long n, SUNContext ctx, double value) {
  NVector v(N_VNew_Serial(n, ctx));
  if (!v) throw RunError("N_VNew_Serial(" + std::to_string(n) + ") returned null");
  N_VConst(value, v.get());
  return v;
}
Matrix make_dense_matrix(long n, SUNContext ctx) {
  Matrix m(SUNDenseMatrix(n, n, ctx));
  if (!m) throw RunError("SUNDenseMatrix returned null");
  return m;
}
LinearSolver make_dense_solver(N_Vector y, SUNMatrix a, SUNContext ctx) {
  LinearSolver s(SUNLinSol_Dense(y, a, ctx));
  if (!s) throw RunError("SUNLinSol_Dense returned null");
  return s;
}
Matrix make_band_matrix(long n, long mu, long ml, SUNContext ctx) {
  Matrix m(SUNBandMatrix(n, mu, ml, ctx));
  if (!m) throw RunError("SUNBandMatrix returned null");
  return m;
}
LinearSolver make_band_solver(N_Vector y, SUNMatrix a, SUNContext ctx) {
  LinearSolver s(SUNLinSol_Band(y, a, ctx));
  if (!s) throw RunError("SUNLinSol_Band returned null");
  return s;
}

std::string cvode_flag_name(int flag) {
  return take(CVodeGetReturnFlagName(flag));
}
std::string kinsol_flag_name(int flag) {
  return take(KINGetReturnFlagName(flag));
}

CvodeMem::CvodeMem(SUNContext ctx) : log_(std::make_unique<ErrorLog>()) {
  mem_ = CVodeCreate(CV_BDF, ctx);
  if (!mem_) throw RunError("CVodeCreate(CV_BDF) returned null");
  CVodeSetErrHandlerFn(mem_, keep_cvode_message, log_.get());
}
CvodeMem::~CvodeMem() {
  if (mem_) CVodeFree(&mem_);
}
void CvodeMem::check(int flag, const char* call) const {
  if (flag >= 0) return;
  std::string msg = std::string(call) + " failed: " + cvode_flag_name(flag);
  if (!log_->last.empty()) msg += " (" + log_->last + ")";
  throw RunError(msg);
}

KinsolMem::KinsolMem(SUNContext ctx) : log_(std::make_unique<ErrorLog>()) {
  mem_ = KINCreate(ctx);
  if (!mem_) throw RunError("KINCreate returned null");
  KINSetErrHandlerFn(mem_, keep_kinsol_message, log_.get());
}
KinsolMem::~KinsolMem() {
  if (mem_) KINFree(&mem_);
}
void KinsolMem::check(int flag, const char* call) const {
  if (flag >= 0) return;
  std::string msg = std::string(call) + " failed: " + kinsol_flag_name(flag);
  if (!log_->last.empty()) msg += " (" + log_->last + ")";
  throw RunError(msg);
}

} // namespace chute::continuum::sun
