// The CVODE integrator's SUNDIALS objects and error routing (rtw/ode/cvode.hpp).
#include "rtw/ode/cvode.hpp"

#include <sunlinsol/sunlinsol_band.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_band.h>
#include <sunmatrix/sunmatrix_dense.h>
#include <sunnonlinsol/sunnonlinsol_fixedpoint.h>

#include "rtw/error.hpp"

namespace rtw::ode {

Cvode::Cvode(int n, Options o) {
  if (SUNContext_Create(nullptr, &ctx_) != 0) throw DataError("cannot create a SUNDIALS context");
  y_ = N_VNew_Serial(n, ctx_);
  // Fused vector operations: one loop per linear combination instead of a call per term (the
  // dense output and the step's updates); every vector CVODE clones from y inherits them.
  if (y_) N_VEnableFusedOps_Serial(y_, SUNTRUE);
  const bool band = o.matrix == Matrix::band;
  a_ = band ? SUNBandMatrix(n, o.upper, o.lower, ctx_) : SUNDenseMatrix(n, n, ctx_);
  mem_ = CVodeCreate(o.method == Method::bdf ? CV_BDF : CV_ADAMS, ctx_);
  if (!y_ || !a_ || !mem_) throw DataError("cannot allocate the CVODE integrator");
  check(CVodeSetErrHandlerFn(mem_, &Cvode::on_error, this), "error handler");
  if (!o.newton) {
    nls_ = SUNNonlinSol_FixedPoint(y_, 0, ctx_);
    if (!nls_) throw DataError("cannot allocate the CVODE fixed-point solver");
    N_VConst(0.0, y_);
    return;
  }
  ls_ = band ? SUNLinSol_Band(y_, a_, ctx_) : SUNLinSol_Dense(y_, a_, ctx_);
  if (!ls_) throw DataError("cannot allocate the CVODE linear solver");
  N_VConst(0.0, y_);
}

void Cvode::init(CVRhsFn rhs, double t0, void* user_data) {
  check(CVodeInit(mem_, rhs, t0, y_), "init");
  check(CVodeSetUserData(mem_, user_data), "user data");
  if (nls_)
    check(CVodeSetNonlinearSolver(mem_, nls_), "nonlinear solver");
  else
    check(CVodeSetLinearSolver(mem_, ls_, a_), "linear solver");
}

void Cvode::tolerances(double rtol, const double* atol) {
  N_Vector v = N_VClone(y_);
  if (!v) throw DataError("cannot allocate the CVODE tolerances");
  const int n = static_cast<int>(N_VGetLength(y_));
  for (int i = 0; i < n; ++i) N_VGetArrayPointer(v)[i] = atol[i];
  const int flag = CVodeSVtolerances(mem_, rtol, v);  // CVODE keeps its own copy
  N_VDestroy(v);
  check(flag, "tolerances");
}

Cvode::~Cvode() {
  if (mem_) CVodeFree(&mem_);
  if (ls_) SUNLinSolFree(ls_);
  if (nls_) SUNNonlinSolFree(nls_);
  if (a_) SUNMatDestroy(a_);
  if (y_) N_VDestroy(y_);
  if (ctx_) SUNContext_Free(&ctx_);
}

void Cvode::on_error(int, const char*, const char* function, char* msg, void* self) {
  auto* cv = static_cast<Cvode*>(self);
  cv->message_ = std::string(function) + ": " + msg;
}

void Cvode::check(int flag, const std::string& what) const {
  if (flag >= 0) return;
  std::string text = "CVODE " + what + " failed (flag " + std::to_string(flag) + ")";
  if (!message_.empty()) text += ": " + message_;
  throw DataError(text);
}

}  // namespace rtw::ode
