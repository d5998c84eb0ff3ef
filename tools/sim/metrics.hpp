#pragma once
// The figures of a closed-loop run: the paper's Table 1 (mean absolute tracking error of p_im in
// bar and of x_egr), the time spent beyond each engine limit, the largest VGT excursion from its
// steady position u_ss(rho), actuator travel, and what the controller had to do (status bits).
#include <nlohmann/json.hpp>

#include "tools/sim/closed_loop.hpp"

namespace empc::sim {

// The engine limits the time-beyond figures count against: the grid config's smoke and boost
// limits (grids/grid_config.hpp, LimitSettings) and the calibration's exhaust pressure bound.
struct EngineLimits {
  double lambda_min = 1.2;    // smoke: lambda_O below it (fuelled samples only)
  double p_im_max_bar = 3.2;  // boost
  double p_em_max_bar = 3.5;  // exhaust manifold pressure
};

struct RunMetrics {
  double e_p_im_bar = 0, e_x_egr = 0;  // mean |p_im - r|, mean |x_egr - r|
  // The same over the fuelled samples only (a fuel cut empties the exhaust of burnt gas, so
  // x_egr drops to 0 whatever the controller does).
  double e_p_im_bar_fuelled = 0, e_x_egr_fuelled = 0;
  double smoke_s = 0, p_im_over_s = 0, p_em_over_s = 0;  // seconds beyond each limit
  double lambda_min_seen = 0;                            // lowest lambda_O on fuelled samples
  double vgt_excursion_pct = 0;                          // largest |u_vgt - u_vgt,ss(rho)|
  double vgt_open_s = 0;  // seconds with the VGT within 0.5 % of fully open (u_max)
  double travel_egr_pct = 0, travel_vgt_pct = 0;              // sum of |u_k - u_(k-1)|
  double travel_egr_pct_per_s = 0, travel_vgt_pct_per_s = 0;  // the same per second
  // Oscillation left after settling (tools/sim/oscillation.hpp): the largest amplitude about the
  // 1 s moving average where rho and r were still for 3 s, percent of the actuator's travel
  // range; NaN when the run never held still that long. osc_judged_s: the time judged.
  double osc_egr_pct = NAN, osc_vgt_pct = NAN, osc_judged_s = 0;
  long theta_clamped = 0, u_clamped = 0, qp_failed = 0;  // samples with the flag
  // With the smoke limiter (LoopOptions::smoke_limiter_lambda): seconds with less fuel than
  // demanded, and the fuel withheld in percent of the demand (the driver's lost torque).
  double fuel_limited_s = 0, fuel_deficit_pct = 0;
  // ... and what it cost the driver: the largest torque withheld [Nm], and the withheld work
  // (torque withheld times speed) in percent of the positive work the demand would have given.
  double torque_withheld_max_Nm = 0, work_withheld_pct = 0;
  // With the EGR smoke guard (LoopOptions::egr_guard): e_x_egr is measured against the map's
  // set-point (the driver's); this is the same against the lowered one the controller was
  // given, and egr_guard_s the seconds it was lowered.
  double e_x_egr_applied = 0, egr_guard_s = 0;
  double seconds = 0;
};

// `u_range_pct`: the actuators' travel ranges u_max - u_min (for the oscillation figure; the
// shipped config's by default, actuator_range(grid) gives a grid's).
RunMetrics run_metrics(const Trace& trace, const EngineLimits& limits, double dt_s,
                       double vgt_max_pct = 100,
                       const Eigen::Vector2d& u_range_pct = Eigen::Vector2d(100, 80));
nlohmann::json metrics_json(const RunMetrics& m);

// Largest absolute differences between two traces of the same scenario (sample by sample).
struct TraceDifference {
  double p_im_bar = 0, x_egr = 0, u_egr_pct = 0, u_vgt_pct = 0;
  double max_any() const;
};
TraceDifference trace_difference(const Trace& a, const Trace& b);

}  // namespace empc::sim
