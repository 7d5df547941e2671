// One CVODE integrator and the SUNDIALS objects it needs, owned together (RAII), for every ODE
// librtw integrates (the quarter car of rtw-qcar, the vehicle-track model of rtw-synth).
// SUNDIALS' own error printing is off: its message comes back in the DataError of check().
#pragma once

#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>

#include <string>

namespace rtw::ode {

class Cvode {
 public:
  enum class Method { bdf, adams };
  enum class Matrix { dense, band };
  struct Options {
    Method method = Method::bdf;
    Matrix matrix = Matrix::dense;
    int upper = 0, lower = 0;  // bandwidths of a band matrix
    // Newton iteration with the linear solver (stiff problems), or fixed-point (functional)
    // iteration without a Jacobian, cheaper per step where the problem is not stiff.
    bool newton = true;
  };
  // n states; the linear solver is attached to the integrator.
  Cvode(int n, Options options);
  explicit Cvode(int n) : Cvode(n, Options{}) {}
  ~Cvode();
  Cvode(const Cvode&) = delete;
  Cvode& operator=(const Cvode&) = delete;

  // CVodeInit from the state in y() at t0, the callbacks' user data, and the linear solver.
  void init(CVRhsFn rhs, double t0, void* user_data);
  // Relative tolerance and an absolute tolerance per state (after init).
  void tolerances(double rtol, const double* atol);
  void* mem() { return mem_; }
  N_Vector y() { return y_; }
  // Throws DataError("CVODE <what> failed (flag F): <SUNDIALS' message>") if flag < 0.
  void check(int flag, const std::string& what) const;

 private:
  static void on_error(int code, const char* module, const char* function, char* msg, void* self);
  SUNContext ctx_ = nullptr;
  N_Vector y_ = nullptr;
  SUNMatrix a_ = nullptr;
  SUNLinearSolver ls_ = nullptr;
  SUNNonlinearSolver nls_ = nullptr;  // fixed-point iteration; null = CVODE's Newton
  void* mem_ = nullptr;
  std::string message_;
};

}  // namespace rtw::ode
