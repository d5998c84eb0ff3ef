#pragma once
// Integration of the engine model over an interval with constant inputs (Boost.Odeint).
//
// Stepper: controlled runge_kutta_dopri5 (explicit, 5th order with an embedded 4th-order error
// estimate, first-same-as-last). The model is only mildly stiff: its fastest modes are the
// actuator lags (25-130 ms) and the manifold filling (eigenvalues of order -10..-300 1/s), so an
// explicit method is stable at steps of several milliseconds, i.e. one or two steps per 20 ms
// sample piece. A Rosenbrock method would take longer steps in theory, but each of them needs a
// Jacobian (8 extra RHS calls by finite differences) and an LU decomposition, and the input
// breakpoints (dead times) cut every sample into pieces of 5-20 ms anyway, which caps any step
// size. `empc bench engine` reports RHS calls per simulated second to back this up.
#include "tools/engine/engine_model.hpp"

namespace empc::engine {

struct IntegratorTolerances {
  double abs = 1e-6, rel = 1e-6;
};

class Integrator {
 public:
  explicit Integrator(IntegratorTolerances tol = {}) : tol_(tol) {}

  // Integrates x from t0 to t1 with the inputs held. Keeps the last step size as the first guess
  // of the next call. Throws std::runtime_error if the step size collapses.
  void integrate(const EngineModel& model, const ModelInputs& u, State& x, double t0, double t1);

  long steps() const { return steps_; }
  long rejected_steps() const { return rejected_; }

 private:
  IntegratorTolerances tol_;
  double h_ = 1e-3;
  long steps_ = 0, rejected_ = 0;
};

}  // namespace empc::engine
