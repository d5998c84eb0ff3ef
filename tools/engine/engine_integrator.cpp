#include "tools/engine/engine_integrator.hpp"

#include <boost/numeric/odeint.hpp>
#include <cmath>
#include <stdexcept>
#include <string>

namespace empc::engine {

namespace odeint = boost::numeric::odeint;

namespace {

// An interval is done when less than this fraction of it remains: the time reached is a sum of
// steps, whose roundoff (about 1e-16 per step) stays far below it.
constexpr double kSpanDone = 1e-12;
// A rejected step below this [s] means the step-size control has collapsed (the model's fastest
// time constants are milliseconds; bench engine prints them), and the run stops with an error.
constexpr double kStepCollapsed_s = 1e-12;

// The controlled-stepper loop shared by the explicit steppers. `h` carries the step size across
// calls; `steps` and `rejected` count.
template <class Controlled>
void controlled_loop(Controlled& stepper, const EngineModel& model, const ModelInputs& u, State& x,
                     double t0, double t1, double& h_keep, long& steps, long& rejected) {
  auto system = [&model, &u](const State& s, State& dsdt, double /*t*/) {
    model.derivatives(s, u, dsdt);
  };
  const double span = t1 - t0;
  double t = t0;
  double h = std::min(h_keep, span);
  int failures = 0;
  while (t1 - t > kSpanDone * span) {
    const bool last = t + h >= t1;
    if (last) h = t1 - t;
    const double h_tried = h;
    const auto result = stepper.try_step(system, x, t, h);
    if (result == odeint::success) {
      ++steps;
      failures = 0;
      // The step size the controller proposes next; a final step shortened to hit t1 keeps the
      // earlier, longer proposal.
      if (!last || h > h_keep) h_keep = h;
      if (last) t = t1;
      const State before = x;
      model.clamp_state(x);
      if constexpr (requires { stepper.reset(); })
        if (x != before) stepper.reset();  // a stored derivative belongs to the unclamped state
    } else {
      ++rejected;
      h_keep = std::min(h_keep, h);
      if (++failures > 200 || h < kStepCollapsed_s)
        throw std::runtime_error("engine model: step size collapsed at t = " + std::to_string(t) +
                                 " s (h = " + std::to_string(h_tried) + " s)");
    }
    if (!std::isfinite(x[kPim]) || !std::isfinite(x[kOmegaT]))
      throw std::runtime_error("engine model: non-finite state at t = " + std::to_string(t));
  }
}

}  // namespace

// GCC flags odeint's copy of a default-constructed RK stepper inside the controller's
// constructor as maybe-uninitialized (the copied members are scratch buffers, written before any
// read); the warning is silenced for this one function only (clang has no such warning).
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
void Integrator::integrate(const EngineModel& model, const ModelInputs& u, State& x, double t0,
                           double t1) {
  if (!(t1 > t0)) return;
  // A fresh controlled stepper per call: a first-same-as-last derivative must not survive a
  // change of the inputs.
  using Checker =
      odeint::default_error_checker<double, odeint::array_algebra, odeint::default_operations>;
  const Checker checker(tol_.abs, tol_.rel);
  switch (tol_.stepper) {
    case StepperKind::dopri5: {
      odeint::controlled_runge_kutta<odeint::runge_kutta_dopri5<State>> stepper(checker);
      controlled_loop(stepper, model, u, x, t0, t1, h_, steps_, rejected_);
      break;
    }
    case StepperKind::cash_karp54: {
      odeint::controlled_runge_kutta<odeint::runge_kutta_cash_karp54<State>> stepper(checker);
      controlled_loop(stepper, model, u, x, t0, t1, h_, steps_, rejected_);
      break;
    }
  }
}
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif

}  // namespace empc::engine
