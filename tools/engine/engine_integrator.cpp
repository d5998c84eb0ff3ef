#include "tools/engine/engine_integrator.hpp"

#include <boost/numeric/odeint.hpp>
#include <cmath>
#include <stdexcept>
#include <string>

namespace empc::engine {

namespace odeint = boost::numeric::odeint;

void Integrator::integrate(const EngineModel& model, const ModelInputs& u, State& x, double t0,
                           double t1) {
  if (!(t1 > t0)) return;
  using Stepper = odeint::runge_kutta_dopri5<State>;
  // A fresh controlled stepper per call: its first-same-as-last derivative must not survive a
  // change of the inputs.
  auto stepper = odeint::make_controlled<Stepper>(tol_.abs, tol_.rel);
  auto system = [&model, &u](const State& s, State& dsdt, double /*t*/) {
    model.derivatives(s, u, dsdt);
  };
  const double span = t1 - t0;
  double t = t0;
  double h = std::min(h_, span);
  int failures = 0;
  while (t1 - t > 1e-12 * span) {
    const bool last = t + h >= t1;
    if (last) h = t1 - t;
    const double h_tried = h;
    const auto result = stepper.try_step(system, x, t, h);
    if (result == odeint::success) {
      ++steps_;
      failures = 0;
      // The step size the controller proposes next; a final step shortened to hit t1 keeps the
      // earlier, longer proposal.
      if (!last || h > h_) h_ = h;
      if (last) t = t1;
      const State before = x;
      model.clamp_state(x);
      if (x != before) stepper.reset();  // the stored derivative belongs to the unclamped state
    } else {
      ++rejected_;
      h_ = std::min(h_, h);
      if (++failures > 200 || h < 1e-12)
        throw std::runtime_error("engine model: step size collapsed at t = " + std::to_string(t) +
                                 " s (h = " + std::to_string(h_tried) + " s)");
    }
    if (!std::isfinite(x[kPim]) || !std::isfinite(x[kOmegaT]))
      throw std::runtime_error("engine model: non-finite state at t = " + std::to_string(t));
  }
}

}  // namespace empc::engine
