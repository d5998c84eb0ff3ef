#include "tools/engine/open_loop.hpp"

#include <time.h>

#include <chrono>
#include <cmath>
#include <sstream>

#include "tools/engine/tolerances.hpp"

namespace empc::engine {

namespace {

double thread_cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

void widen(StateRange& r, double v) {
  r.min = std::min(r.min, v);
  r.max = std::max(r.max, v);
}

}  // namespace

OpenLoopResult run_open_loop(EnginePlant& plant, const DriveCycle& cycle, long samples) {
  OpenLoopResult r;
  const long n = samples > 0 ? std::min<long>(samples, static_cast<long>(cycle.size()))
                             : static_cast<long>(cycle.size());
  auto inputs = [&](long k) {
    const auto i = static_cast<std::size_t>(k);
    return grids::PlantInputs{cycle.n_e_rpm[i], cycle.u_delta_mg[i], cycle.u_egr_pct[i],
                              cycle.u_vgt_pct[i]};
  };
  plant.reset(inputs(0));
  const long rhs0 = plant.rhs_evaluations();
  const long steps0 = plant.integrator().steps(), rej0 = plant.integrator().rejected_steps();
  double sq = 0;
  long counted = 0;
  const auto start = std::chrono::steady_clock::now();
  const double cpu0 = thread_cpu_seconds();
  for (long k = 0; k < n; ++k) {
    const grids::PlantOutputs y = plant.step(inputs(k), cycle.dt_s);
    const State& x = plant.state();
    for (int i = 0; i < kStates; ++i) {
      if (!std::isfinite(x[i])) r.all_finite = false;
      widen(r.states[i], x[i]);
    }
    for (double v :
         {y.p_im_Pa, y.p_em_Pa, y.x_egr, y.W_c_kg_s, y.lambda_O, y.omega_t_rad_s, y.M_e_Nm})
      if (!std::isfinite(v)) r.all_finite = false;
    widen(r.p_im, y.p_im_Pa);
    widen(r.p_em, y.p_em_Pa);
    widen(r.x_egr, y.x_egr);
    widen(r.W_c, y.W_c_kg_s);
    widen(r.lambda_O, y.lambda_O);
    widen(r.omega_t, y.omega_t_rad_s);
    widen(r.M_e, y.M_e_Nm);
    if (!cycle.motoring[static_cast<std::size_t>(k)]) {
      const double e = y.M_e_Nm - cycle.torque_Nm[static_cast<std::size_t>(k)];
      sq += e * e;
      ++counted;
    }
  }
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  r.cpu_s = thread_cpu_seconds() - cpu0;
  r.samples = n;
  r.simulated_s = static_cast<double>(n) * cycle.dt_s;
  r.rhs_evaluations = plant.rhs_evaluations() - rhs0;
  r.steps = plant.integrator().steps() - steps0;
  r.rejected_steps = plant.integrator().rejected_steps() - rej0;
  r.torque_rms_error_Nm = counted ? std::sqrt(sq / static_cast<double>(counted)) : 0;
  return r;
}

std::string check_physical(const OpenLoopResult& r, const EngineParameters& p) {
  std::ostringstream bad;
  if (!r.all_finite) bad << "non-finite state or output; ";
  auto in = [&](const char* name, const StateRange& s, double lo, double hi) {
    if (s.min < lo || s.max > hi)
      bad << name << " in [" << s.min << ", " << s.max << "], expected [" << lo << ", " << hi
          << "]; ";
  };
  in("p_im", r.states[kPim], 0.5 * p.p_amb, 10 * p.p_amb);
  in("p_em", r.states[kPem], p.p_amb, 20 * p.p_amb);
  in("X_Oim", r.states[kXOim], 0, p.X_Oc);
  in("X_Oem", r.states[kXOem], 0, p.X_Oc);
  in("omega_t", r.states[kOmegaT], 100, 200000 * 3.14159265358979 / 30);
  // The EGR actuator overshoots (K_egr > 1), so its lag states stay in the command range but the
  // combined position may leave it briefly; the lag states themselves may not.
  in("u_egr1", r.states[kUegr1], p.ranges.u_egr_min - kRoundoffSlack,
     p.ranges.u_egr_max + kRoundoffSlack);
  in("u_egr2", r.states[kUegr2], p.ranges.u_egr_min - kRoundoffSlack,
     p.ranges.u_egr_max + kRoundoffSlack);
  in("u_vgt", r.states[kUvgt], p.ranges.u_vgt_min - kRoundoffSlack,
     p.ranges.u_vgt_max + kRoundoffSlack);
  in("x_egr", r.x_egr, 0, 0.9);
  in("W_c", r.W_c, 1e-4, 2);
  return bad.str();
}

}  // namespace empc::engine
