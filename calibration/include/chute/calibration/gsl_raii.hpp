#pragma once
// Owning handles for the GSL objects the calibration allocates: each is freed by its own
// function on every path (normal return, early return, exception).
#include <gsl/gsl_matrix.h>
#include <gsl/gsl_multifit_nlinear.h>
#include <gsl/gsl_rng.h>
#include <gsl/gsl_vector.h>

#include <memory>

namespace chute::calibration {

struct GslVectorFree {
  void operator()(gsl_vector* v) const noexcept { gsl_vector_free(v); }
};
struct GslMatrixFree {
  void operator()(gsl_matrix* m) const noexcept { gsl_matrix_free(m); }
};
struct GslNlinearFree {
  void operator()(gsl_multifit_nlinear_workspace* w) const noexcept {
    gsl_multifit_nlinear_free(w);
  }
};
struct GslRngFree {
  void operator()(gsl_rng* r) const noexcept { gsl_rng_free(r); }
};

using VectorPtr = std::unique_ptr<gsl_vector, GslVectorFree>;
using MatrixPtr = std::unique_ptr<gsl_matrix, GslMatrixFree>;
using NlinearWorkspacePtr = std::unique_ptr<gsl_multifit_nlinear_workspace, GslNlinearFree>;
using RngPtr = std::unique_ptr<gsl_rng, GslRngFree>;

} // namespace chute::calibration
