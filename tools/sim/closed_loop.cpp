#include "tools/sim/closed_loop.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include "common/error.hpp"
#include "common/progress.hpp"
#include "grids/lpv.hpp"
#include "tools/sim/egr_smoke_guard.hpp"
#include "tools/sim/measurement_filter.hpp"
#include "tools/sim/smoke_limiter.hpp"

namespace empc::sim {

const char* const kTraceCsvHeader =
    "t_s,n_e_rpm,u_delta_mg,r_p_im_Pa,r_x_egr,p_im_Pa,x_egr,u_egr_pct,u_vgt_pct,u_ff_egr_pct,"
    "u_ff_vgt_pct,lambda_O,p_em_Pa,status,r_x_egr_applied";

void set_ecu(LoopOptions& o, const grids::EcuSettings& ecu) {
  o.smoke_limiter_lambda = ecu.smoke_limiter.enabled ? ecu.smoke_limiter.lambda_min : 0;
  o.filter = ecu.measurement_filter;
}

Trace run_closed_loop(const grids::Grid& grid, grids::Plant& plant, LoopController& controller,
                      Scheme scheme, const Scenario& s, const LoopOptions& o) {
  Trace tr;
  tr.scenario = s.name;
  tr.scheme = scheme_name(scheme);
  if (s.size() == 0) return tr;
  const grids::LpvPoint at0 = grids::interpolate(grid, s.n_e_rpm[0], s.fuel_mg[0]);
  grids::PlantInputs in{s.n_e_rpm[0], s.fuel_mg[0], at0.u_ss[0], at0.u_ss[1]};
  plant.reset(in);
  grids::PlantOutputs y = plant.outputs();
  controller.reset_to(at0.u_ss);
  if (o.shadow) {
    o.shadow->reset_to(at0.u_ss);
    tr.shadow_max_du_pct = 0;
  }
  std::mt19937_64 rng(o.noise_seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  const bool noisy = (o.noise_sd.array() > 0).any();
  const std::size_t per_tick = std::max<std::size_t>(1, std::lround(1.0 / s.dt_s));
  tr.rows.reserve(s.size());
  SmokeLimiter limiter(o.smoke_limiter_lambda);
  EgrSmokeGuard guard(o.egr_guard, s.dt_s);
  MeasurementFilter filter(o.filter, s.dt_s);
  double w_last = s.fuel_mg[0];
  for (std::size_t k = 0; k < s.size(); ++k) {
    const double n = s.n_e_rpm[k];
    const double w = limiter.fuel(s.fuel_mg[k], w_last, y, n);
    const double lambda_expected = expected_lambda(y.lambda_O, w_last, w);
    w_last = w;
    const grids::LpvPoint at = grids::interpolate(grid, n, w);
    Eigen::Vector2d r = s.hold_setpoint ? at0.r : at.r;
    if (!s.r_offset.empty()) r += s.r_offset[k];
    ControlInput ci;
    ci.x = Eigen::Vector2d(y.p_im_Pa * 1e-5, y.x_egr);
    if (noisy) ci.x += Eigen::Vector2d(o.noise_sd[0] * gauss(rng), o.noise_sd[1] * gauss(rng));
    ci.x = filter.step(ci.x);
    ci.r = r;
    ci.r[1] *= guard.step(lambda_expected);
    ci.speed_rpm = n;
    ci.fuel_mg = w;
    const ControlOutput u = controller.step(ci, scheme);
    if (o.shadow) {
      const ControlOutput v = o.shadow->step(ci, scheme);
      tr.shadow_max_du_pct = std::max(tr.shadow_max_du_pct, (u.u - v.u).cwiseAbs().maxCoeff());
    }
    tr.rows.push_back(TraceRow{s.dt_s * static_cast<double>(k), n, w, r[0] * 1e5, r[1], y.p_im_Pa,
                               y.x_egr, u.u[0], u.u[1], u.u_ff[0], u.u_ff[1], y.lambda_O, y.p_em_Pa,
                               u.flags, at.u_ss[1], limiter.on() ? s.fuel_mg[k] : NAN, y.M_e_Nm,
                               limiter.on() ? (s.fuel_mg[k] - w) * o.torque_per_mg : NAN, ci.r[1]});
    in = grids::PlantInputs{n, w, u.u[0], u.u[1]};
    y = plant.step(in, s.dt_s);
    if (o.progress && (k + 1) % per_tick == 0) o.progress->tick();
  }
  return tr;
}

std::string trace_csv(const Trace& t) {
  std::string out = std::string(kTraceCsvHeader) + "\n";
  char line[512];
  for (const TraceRow& r : t.rows) {
    std::snprintf(line, sizeof line,
                  "%.2f,%.3f,%.4f,%.3f,%.6f,%.3f,%.6f,%.6f,%.6f,%.6f,%.6f,%.5f,%.3f,%u,%.6f\n",
                  r.t_s, r.n_e_rpm, r.u_delta_mg, r.r_p_im_Pa, r.r_x_egr, r.p_im_Pa, r.x_egr,
                  r.u_egr_pct, r.u_vgt_pct, r.u_ff_egr_pct, r.u_ff_vgt_pct, r.lambda_O, r.p_em_Pa,
                  r.status, std::isnan(r.r_x_egr_applied) ? r.r_x_egr : r.r_x_egr_applied);
    out += line;
  }
  return out;
}

}  // namespace empc::sim
