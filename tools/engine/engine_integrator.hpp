#pragma once
// Integration of the engine model over an interval with constant inputs (Boost.Odeint).
//
// Stepper: a controlled explicit 5(4) Runge-Kutta pair, runge_kutta_cash_karp54 by default. The
// model is only mildly stiff: at the steady states along the WHTC its Jacobian's eigenvalues
// span -76 1/s (manifold filling, actuator lags of 25-130 ms) to -0.3 1/s (turbo), measured by
// `empc bench engine` (tools/engine/linearise.hpp). An explicit 5(4) pair is stable up to
// |lambda| h of about 3.3, i.e. steps of 40 ms, and the dead-time breakpoints cut each 20 ms sample
// into pieces of 5 and 15 ms anyway, which caps any step. That leaves no room for an implicit
// method to pay for its Jacobian (8 extra RHS calls by finite differences) and LU per step;
// besides, odeint's rosenbrock4 needs uBLAS, whose allocator use does not compile as C++20 with
// Boost 1.74. Between the two explicit pairs, measured on the open-loop WHTC (`empc bench engine
// --stepper`): most pieces take a single step, and each piece starts with fresh inputs, so dopri5's
// first-same-as-last saving rarely materialises while its fresh start costs a 7th evaluation;
// Cash-Karp needs 6 per step and came out about 20 % cheaper (8.1 vs 10.4 RHS calls per sample,
// fewer rejected steps too).
#include "tools/engine/engine_model.hpp"

namespace empc::engine {

enum class StepperKind {
  cash_karp54,  // controlled runge_kutta_cash_karp54 (the default)
  dopri5,       // controlled runge_kutta_dopri5 (first-same-as-last; for comparison)
};

struct IntegratorOptions {
  double abs = 1e-6, rel = 1e-6;
  StepperKind stepper = StepperKind::cash_karp54;
};

class Integrator {
 public:
  explicit Integrator(IntegratorOptions tol = {}) : tol_(tol) {}

  // Integrates x from t0 to t1 with the inputs held. Keeps the last step size as the first guess
  // of the next call. Throws std::runtime_error if the step size collapses.
  void integrate(const EngineModel& model, const ModelInputs& u, State& x, double t0, double t1);

  const IntegratorOptions& options() const { return tol_; }
  long steps() const { return steps_; }
  long rejected_steps() const { return rejected_; }

 private:
  IntegratorOptions tol_;
  double h_ = 1e-3;
  long steps_ = 0, rejected_ = 0;
};

}  // namespace empc::engine
