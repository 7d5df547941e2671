// The CVODE integrator's SUNDIALS objects and error routing (rtw/ode/cvode.hpp).
#include "rtw/ode/cvode.hpp"

#include <sunlinsol/sunlinsol_band.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_band.h>
#include <sunmatrix/sunmatrix_dense.h>

#include "rtw/error.hpp"

namespace rtw::ode {

Cvode::Cvode(int n, Options o) {
  if (SUNContext_Create(nullptr, &ctx_) != 0) throw DataError("cannot create a SUNDIALS context");
  y_ = N_VNew_Serial(n, ctx_);
  const bool band = o.matrix == Matrix::band;
  a_ = band ? SUNBandMatrix(n, o.upper, o.lower, ctx_) : SUNDenseMatrix(n, n, ctx_);
  mem_ = CVodeCreate(o.method == Method::bdf ? CV_BDF : CV_ADAMS, ctx_);
  if (!y_ || !a_ || !mem_) throw DataError("cannot allocate the CVODE integrator");
  check(CVodeSetErrHandlerFn(mem_, &Cvode::on_error, this), "error handler");
  ls_ = band ? SUNLinSol_Band(y_, a_, ctx_) : SUNLinSol_Dense(y_, a_, ctx_);
  if (!ls_) throw DataError("cannot allocate the CVODE linear solver");
  N_VConst(0.0, y_);
}

void Cvode::init(CVRhsFn rhs, double t0, void* user_data) {
  check(CVodeInit(mem_, rhs, t0, y_), "init");
  check(CVodeSetUserData(mem_, user_data), "user data");
  check(CVodeSetLinearSolver(mem_, ls_, a_), "linear solver");
}

Cvode::~Cvode() {
  if (mem_) CVodeFree(&mem_);
  if (ls_) SUNLinSolFree(ls_);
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
