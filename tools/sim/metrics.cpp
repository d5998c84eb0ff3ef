#include "tools/sim/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "empc/empc.h"
#include "tools/sim/oscillation.hpp"

namespace empc::sim {

namespace {
// A sample counts as fuel-limited when the limiter withholds more than this: well above the
// rounding of the limiter's product, well below a torque a driver would notice.
constexpr double kFuelLimitedMg = 0.01;
// A sample counts as guarded when the guard lowers r_x_egr by more than this: far above the
// rounding of a scale of 1, far below any x_egr error the tables show.
constexpr double kGuardedXegr = 1e-6;
constexpr double kRadPerSPerRpm = std::numbers::pi / 30;  // engine speed rpm -> rad/s
}  // namespace

RunMetrics run_metrics(const Trace& t, const EngineLimits& lim, double dt, double vgt_max,
                       const Eigen::Vector2d& u_range) {
  RunMetrics m;
  if (t.rows.empty()) return m;
  m.lambda_min_seen = INFINITY;
  long fuelled = 0;
  double demand = 0, withheld = 0, work_demand = 0, work_withheld = 0;
  for (std::size_t k = 0; k < t.rows.size(); ++k) {
    const TraceRow& r = t.rows[k];
    m.e_p_im_bar += std::abs(r.p_im_Pa - r.r_p_im_Pa) * 1e-5;
    m.e_x_egr += std::abs(r.x_egr - r.r_x_egr);
    const double r_applied = std::isnan(r.r_x_egr_applied) ? r.r_x_egr : r.r_x_egr_applied;
    m.e_x_egr_applied += std::abs(r.x_egr - r_applied);
    if (r_applied < r.r_x_egr - kGuardedXegr) m.egr_guard_s += dt;
    if (r.u_delta_mg > 0) {
      ++fuelled;
      m.e_p_im_bar_fuelled += std::abs(r.p_im_Pa - r.r_p_im_Pa) * 1e-5;
      m.e_x_egr_fuelled += std::abs(r.x_egr - r.r_x_egr);
      if (r.lambda_O < lim.lambda_min) m.smoke_s += dt;
      m.lambda_min_seen = std::min(m.lambda_min_seen, r.lambda_O);
    }
    if (r.p_im_Pa * 1e-5 > lim.p_im_max_bar) m.p_im_over_s += dt;
    if (r.p_em_Pa * 1e-5 > lim.p_em_max_bar) m.p_em_over_s += dt;
    m.vgt_excursion_pct = std::max(m.vgt_excursion_pct, std::abs(r.u_vgt_pct - r.u_ss_vgt_pct));
    if (r.u_vgt_pct >= vgt_max - 0.5) m.vgt_open_s += dt;
    if (std::isfinite(r.u_delta_demand_mg)) {
      demand += r.u_delta_demand_mg;
      withheld += r.u_delta_demand_mg - r.u_delta_mg;
      if (r.u_delta_mg < r.u_delta_demand_mg - kFuelLimitedMg) m.fuel_limited_s += dt;
    }
    if (std::isfinite(r.torque_withheld_Nm) && std::isfinite(r.M_e_Nm)) {
      const double omega = r.n_e_rpm * kRadPerSPerRpm;
      m.torque_withheld_max_Nm = std::max(m.torque_withheld_max_Nm, r.torque_withheld_Nm);
      work_demand += std::max(0.0, r.M_e_Nm + r.torque_withheld_Nm) * omega * dt;
      work_withheld += r.torque_withheld_Nm * omega * dt;
    }
    if (k > 0) {
      m.travel_egr_pct += std::abs(r.u_egr_pct - t.rows[k - 1].u_egr_pct);
      m.travel_vgt_pct += std::abs(r.u_vgt_pct - t.rows[k - 1].u_vgt_pct);
    }
    if (r.status & (EMPC_F_THETA_FB_CLAMPED | EMPC_F_THETA_FF_CLAMPED)) ++m.theta_clamped;
    if (r.status & EMPC_F_U_CLAMPED) ++m.u_clamped;
    if (r.status & kSimQpFailed) ++m.qp_failed;
  }
  const double n = static_cast<double>(t.rows.size());
  m.e_p_im_bar /= n;
  m.e_x_egr /= n;
  m.e_x_egr_applied /= n;
  m.e_p_im_bar_fuelled = fuelled ? m.e_p_im_bar_fuelled / static_cast<double>(fuelled) : NAN;
  m.e_x_egr_fuelled = fuelled ? m.e_x_egr_fuelled / static_cast<double>(fuelled) : NAN;
  m.seconds = n * dt;
  m.fuel_deficit_pct = demand > 0 ? 100 * withheld / demand : 0;
  m.work_withheld_pct = work_demand > 0 ? 100 * work_withheld / work_demand : 0;
  m.travel_egr_pct_per_s = m.travel_egr_pct / m.seconds;
  m.travel_vgt_pct_per_s = m.travel_vgt_pct / m.seconds;
  const Oscillation osc = measure_oscillation(t, dt, u_range);
  m.osc_egr_pct = osc.egr_pct;
  m.osc_vgt_pct = osc.vgt_pct;
  m.osc_judged_s = osc.judged_s;
  if (!std::isfinite(m.lambda_min_seen)) m.lambda_min_seen = NAN;
  return m;
}

nlohmann::json metrics_json(const RunMetrics& m) {
  auto num = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); };
  return {{"e_p_im_bar", m.e_p_im_bar},
          {"e_x_egr", m.e_x_egr},
          {"e_p_im_bar_fuelled", num(m.e_p_im_bar_fuelled)},
          {"e_x_egr_fuelled", num(m.e_x_egr_fuelled)},
          {"smoke_s", m.smoke_s},
          {"p_im_over_s", m.p_im_over_s},
          {"p_em_over_s", m.p_em_over_s},
          {"lambda_min_seen", num(m.lambda_min_seen)},
          {"vgt_excursion_pct", m.vgt_excursion_pct},
          {"vgt_open_s", m.vgt_open_s},
          {"fuel_limited_s", m.fuel_limited_s},
          {"fuel_deficit_pct", m.fuel_deficit_pct},
          {"torque_withheld_max_Nm", m.torque_withheld_max_Nm},
          {"work_withheld_pct", m.work_withheld_pct},
          {"e_x_egr_applied", m.e_x_egr_applied},
          {"egr_guard_s", m.egr_guard_s},
          {"travel_egr_pct", m.travel_egr_pct},
          {"travel_vgt_pct", m.travel_vgt_pct},
          {"theta_clamped_samples", m.theta_clamped},
          {"u_clamped_samples", m.u_clamped},
          {"qp_failed_samples", m.qp_failed},
          {"seconds", m.seconds},
          {"travel_egr_pct_per_s", m.travel_egr_pct_per_s},
          {"travel_vgt_pct_per_s", m.travel_vgt_pct_per_s},
          {"osc_egr_pct", num(m.osc_egr_pct)},
          {"osc_vgt_pct", num(m.osc_vgt_pct)},
          {"osc_judged_s", m.osc_judged_s}};
}

double TraceDifference::max_any() const {
  return std::max({p_im_bar, x_egr, u_egr_pct, u_vgt_pct});
}

TraceDifference trace_difference(const Trace& a, const Trace& b) {
  if (a.rows.size() != b.rows.size())
    throw std::invalid_argument("trace_difference: traces of different lengths");
  TraceDifference d;
  for (std::size_t k = 0; k < a.rows.size(); ++k) {
    const TraceRow &p = a.rows[k], &q = b.rows[k];
    d.p_im_bar = std::max(d.p_im_bar, std::abs(p.p_im_Pa - q.p_im_Pa) * 1e-5);
    d.x_egr = std::max(d.x_egr, std::abs(p.x_egr - q.x_egr));
    d.u_egr_pct = std::max(d.u_egr_pct, std::abs(p.u_egr_pct - q.u_egr_pct));
    d.u_vgt_pct = std::max(d.u_vgt_pct, std::abs(p.u_vgt_pct - q.u_vgt_pct));
  }
  return d;
}

}  // namespace empc::sim
