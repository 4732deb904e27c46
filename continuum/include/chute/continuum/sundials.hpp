#pragma once
/// @file
/// @brief RAII handles for the SUNDIALS 6.4 objects the continuum model uses (v6 API only).
///
/// Every object is created from one sun::Context that must outlive it: declare the Context
/// member first so it is destroyed last. Failures throw chute::RunError naming the call, the
/// flag name (CVodeGetReturnFlagName / KINGetReturnFlagName) and SUNDIALS' own message, which
/// the error handler captures instead of printing it to stderr.
#include <cvode/cvode.h>
#include <kinsol/kinsol.h>
#include <memory>
#include <nvector/nvector_serial.h>
#include <string>
#include <sundials/sundials_context.h>
#include <sundials/sundials_linearsolver.h>
#include <sundials/sundials_matrix.h>

namespace chute::continuum::sun {

/// Owns a SUNContext (SUNContext_Create(NULL, &ctx) in v6).
class Context {
public:
  Context();
  ~Context();
  Context(const Context&) = delete;
  Context& operator=(const Context&) = delete;
  operator SUNContext() const noexcept { return ctx_; }

private:
  SUNContext ctx_ = nullptr;
};

struct NVectorDeleter {
  void operator()(N_Vector v) const noexcept { N_VDestroy(v); }
};
struct MatrixDeleter {
  void operator()(SUNMatrix m) const noexcept { SUNMatDestroy(m); }
};
struct LinearSolverDeleter {
  void operator()(SUNLinearSolver s) const noexcept { SUNLinSolFree(s); }
};
using NVector = std::unique_ptr<std::remove_pointer_t<N_Vector>, NVectorDeleter>;
using Matrix = std::unique_ptr<std::remove_pointer_t<SUNMatrix>, MatrixDeleter>;
using LinearSolver = std::unique_ptr<std::remove_pointer_t<SUNLinearSolver>, LinearSolverDeleter>;

/// N_VNew_Serial(n, ctx), filled with `value`; throws RunError if SUNDIALS returns null.
NVector make_vector(long n, SUNContext ctx, double value = 0.0);
/// SUNDenseMatrix(n, n, ctx) and SUNLinSol_Dense(y, A, ctx).
Matrix make_dense_matrix(long n, SUNContext ctx);
LinearSolver make_dense_solver(N_Vector y, SUNMatrix a, SUNContext ctx);
/// SUNBandMatrix(n, mu, ml, ctx) (storage bandwidth mu + ml for the LU fill) and SUNLinSol_Band.
Matrix make_band_matrix(long n, long mu, long ml, SUNContext ctx);
LinearSolver make_band_solver(N_Vector y, SUNMatrix a, SUNContext ctx);

/// Last message SUNDIALS reported through the error handler (kept, not printed).
struct ErrorLog {
  std::string last;
};

/// Owns CVODE memory: CVodeCreate(CV_BDF, ctx) ... CVodeFree.
class CvodeMem {
public:
  explicit CvodeMem(SUNContext ctx);
  ~CvodeMem();
  CvodeMem(const CvodeMem&) = delete;
  CvodeMem& operator=(const CvodeMem&) = delete;
  void* get() const noexcept { return mem_; }
  /// Throws RunError "<call> failed: <CV_FLAG_NAME> (<message>)" when flag < 0.
  void check(int flag, const char* call) const;
  const std::string& last_message() const noexcept { return log_->last; }

private:
  void* mem_ = nullptr;
  std::unique_ptr<ErrorLog> log_;
};

/// Owns KINSOL memory: KINCreate(ctx) ... KINFree.
class KinsolMem {
public:
  explicit KinsolMem(SUNContext ctx);
  ~KinsolMem();
  KinsolMem(const KinsolMem&) = delete;
  KinsolMem& operator=(const KinsolMem&) = delete;
  void* get() const noexcept { return mem_; }
  void check(int flag, const char* call) const;
  const std::string& last_message() const noexcept { return log_->last; }

private:
  void* mem_ = nullptr;
  std::unique_ptr<ErrorLog> log_;
};

/// Flag names as SUNDIALS spells them (the C functions return malloc'd strings; these free them).
std::string cvode_flag_name(int flag);
std::string kinsol_flag_name(int flag);

} // namespace chute::continuum::sun
