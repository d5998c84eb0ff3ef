#include "grids/grid_config.hpp"

#include <algorithm>

#include "common/json_read.hpp"

namespace empc::grids {

namespace {

std::vector<double> increasing(const JsonReader& r, const std::string& key, int size) {
  const Eigen::VectorXd v = r.vector(key, size);
  for (Eigen::Index k = 1; k < v.size(); ++k)
    if (!(v(k) > v(k - 1))) r.fail(key, "strictly increasing values");
  return {v.data(), v.data() + v.size()};
}

Eigen::Vector2d pair(const JsonReader& r, const std::string& key) {
  return r.vector(key, 2);
}

// The `calibration` section; c's actuator limits are read already (the margins refer to them).
void read_calibration(const JsonReader& cal, GridConfig& c) {
  auto& cs = c.calibration;
  cs.lambda_target = cal.number_in("lambda_target", 1.0, 5.0);
  cs.dp_pump_max_bar = cal.number_in("dp_pump_max_bar", 0.0, 10.0);
  cs.dp_egr_min_bar = cal.number_in("dp_egr_min_bar", 0.0, 10.0);
  if (cs.dp_egr_min_bar >= cs.dp_pump_max_bar)
    cal.fail("dp_egr_min_bar", "a value below dp_pump_max_bar (else no point may use EGR)");
  cs.omega_t_max_rad_s = cal.number_in("omega_t_max_rad_s", 100.0, 1e5);
  cs.p_em_max_bar = cal.number_in("p_em_max_bar", 1.0, 30.0);
  cs.x_egr_max = cal.number_in("x_egr_max", 0.0, 0.9);
  cs.x_egr_min = cal.number_in("x_egr_min", 0.0, 0.9);
  if (cs.x_egr_min >= cs.x_egr_max && cs.x_egr_min > 0)
    cal.fail("x_egr_min", "a value below x_egr_max (0 = never shut the EGR valve)");
  cs.p_im_margin_bar = cal.number_in("p_im_margin_bar", 0.0, 2.0);
  cs.lambda_target_full_load = cal.number_in("lambda_target_full_load", 1.0, 5.0);
  cs.pump_weight = cal.number_in("pump_weight", 0.0, 10.0);
  cs.valve_weight = cal.number_in("valve_weight", 0.0, 10.0);
  cs.scan = cal.integer("scan");
  if (cs.scan != 0 && (cs.scan < 2 || cs.scan > 50)) cal.fail("scan", "0 or 2..50");
  cs.u_min = c.u_min;
  cs.u_max = c.u_max;
  cs.margin = pair(cal, "margin_pct");
  cs.margin_min = pair(cal, "margin_min_pct");
  const Eigen::Array2d travel = (c.u_max - c.u_min).array();
  // Both margins leave room for a set-point: 2 margin < travel.
  if (!(cs.margin.array() >= 0).all() || !(2 * cs.margin.array() < travel).all())
    cal.fail("margin_pct", "values in [0, (u_max - u_min) / 2) of actuators");
  if (!(cs.margin_min.array() >= 0).all() || !(cs.margin_min.array() <= cs.margin.array()).all())
    cal.fail("margin_min_pct", "values in [0, margin_pct]");
  cs.margin_weight = pair(cal, "margin_weight");
  if (!(cs.margin_weight.array() >= 0).all() || !(cs.margin_weight.array() <= 1e6).all())
    cal.fail("margin_weight", "two values in [0, 1e6]");
  cs.smooth_weight = cal.number_in("smooth_weight", 0.0, 100.0);
  cs.u_start = pair(cal, "u_start_pct");
  cs.max_evals = cal.integer("max_evals");
  if (cs.max_evals < 10) cal.fail("max_evals", "at least 10");
}

// The `setpoint` section (closed-loop set-point management, SetpointSettings).
SetpointSettings read_setpoint(const JsonReader& sp) {
  SetpointSettings s;
  const JsonReader g = sp.object("egr_smoke_guard");
  auto& e = s.egr_smoke_guard;
  e.enabled = g.boolean("enabled");
  e.lambda_zero = g.number_in("lambda_zero", 0.5, 5.0);
  e.lambda_full = g.number_in("lambda_full", 0.5, 5.0);
  if (!(e.lambda_full > e.lambda_zero))
    g.fail("lambda_full", "a value above lambda_zero (the scale falls from 1 to 0 between them)");
  e.recover_per_s = g.number_in("recover_per_s", 1e-3, 1e3);
  return s;
}

// Longest measurement-filter time constant accepted: far slower than the air path's own time
// constants (about 0.1-2.5 s), a filter would be the slowest part of the loop.
constexpr double kFilterTauMax_s = 1.0;

// The `ecu` section (EcuSettings). `lambda_floor`: limits.lambda_min, which a smoke limiter may
// not set below (it would let the engine smoke).
EcuSettings read_ecu(const JsonReader& ecu, double lambda_floor) {
  EcuSettings s;
  const JsonReader sl = ecu.object("smoke_limiter");
  s.smoke_limiter.enabled = sl.boolean("enabled");
  s.smoke_limiter.lambda_min = sl.number_in("lambda_min", 1.0, 5.0);
  if (s.smoke_limiter.lambda_min < lambda_floor)
    sl.fail("lambda_min", "a value at or above limits.lambda_min (the smoke limit)");
  const JsonReader mf = ecu.object("measurement_filter");
  s.measurement_filter.tau_p_im_s = mf.number_in("tau_p_im_s", 0.0, kFilterTauMax_s);
  s.measurement_filter.tau_x_egr_s = mf.number_in("tau_x_egr_s", 0.0, kFilterTauMax_s);
  return s;
}

}  // namespace

GridConfig load_grid_config(const std::filesystem::path& path) {
  const JsonReader root = JsonReader::from_file(path);
  GridConfig c;
  c.source = path.string();
  const int version = root.integer("version");
  if (version != 1) root.fail("version", "1", std::to_string(version));
  c.dt_s = root.number_in("sample_time_s", 1e-4, 1.0);

  const JsonReader grid = root.object("grid");
  c.n_e_rpm = increasing(grid, "n_e_rpm", kSpeeds);
  c.fuel_mg = increasing(grid, "fuel_mg", kFuels);
  if (c.fuel_mg.front() <= 0) grid.fail("fuel_mg", "positive fuel values");
  const JsonReader fl = grid.object("full_load");
  const Eigen::VectorXd fl_n = fl.vector("n_e_rpm");
  c.full_load_n_e_rpm = increasing(fl, "n_e_rpm", static_cast<int>(fl_n.size()));
  if (c.full_load_n_e_rpm.size() < 2) fl.fail("n_e_rpm", "at least two speeds");
  const Eigen::VectorXd fl_q = fl.vector("fuel_mg", static_cast<int>(fl_n.size()));
  c.full_load_fuel_mg.assign(fl_q.data(), fl_q.data() + fl_q.size());

  const JsonReader act = root.object("actuators");
  c.u_min = pair(act, "u_min_pct");
  c.u_max = pair(act, "u_max_pct");
  if (!(c.u_max.array() > c.u_min.array()).all()) act.fail("u_max_pct", "u_max > u_min");

  const JsonReader cal = root.object("calibration");
  read_calibration(cal, c);
  auto& cs = c.calibration;

  const JsonReader ex = root.object("excitation");
  auto& es = c.excitation;
  es.train_s = ex.number_in("train_s", 1.0, 3600.0);
  es.valid_s = ex.number_in("valid_s", 1.0, 3600.0);
  es.hold_min_s = ex.number_in("hold_min_s", c.dt_s, 100.0);
  es.hold_max_s = ex.number_in("hold_max_s", es.hold_min_s, 100.0);
  es.amp_egr_pct = ex.number_in("amp_egr_pct", 0.0, 50.0);
  es.amp_vgt_pct = ex.number_in("amp_vgt_pct", 0.0, 50.0);
  es.amp_fuel_rel = ex.number_in("amp_fuel_rel", 0.0, 0.5);
  es.levels = ex.integer("levels");
  if (es.levels < 2) ex.fail("levels", "at least 2 (2 = PRBS)");
  es.seed = static_cast<unsigned>(ex.integer("seed"));
  es.gain_prior_weight = ex.number_in("gain_prior_weight", 0.0, 100.0);

  const JsonReader lim = root.object("limits");
  c.limits.lambda_min = lim.number_in("lambda_min", 0.5, 5.0);
  c.limits.p_im_max_bar = lim.number_in("p_im_max_bar", 1.0, 10.0);
  cs.p_im_max_bar = c.limits.p_im_max_bar;
  if (cs.p_im_margin_bar >= cs.p_im_max_bar - 1.0)
    cal.fail("p_im_margin_bar",
             "a value leaving a set-point above ambient below limits.p_im_max_bar");
  if (cs.lambda_target <= c.limits.lambda_min)
    cal.fail("lambda_target", "a value above limits.lambda_min (the margin must be positive)");
  if (cs.lambda_target_full_load <= c.limits.lambda_min ||
      cs.lambda_target_full_load > cs.lambda_target)
    cal.fail("lambda_target_full_load", "a value in (limits.lambda_min, lambda_target]");

  c.setpoint = read_setpoint(root.object("setpoint"));
  c.ecu = read_ecu(root.object("ecu"), c.limits.lambda_min);
  c.tuning = read_tuning_config(root.object("tuning"));
  return c;
}

double full_load_fuel(const GridConfig& config, double n_e_rpm) {
  const auto& n = config.full_load_n_e_rpm;
  const auto& q = config.full_load_fuel_mg;
  if (n_e_rpm <= n.front()) return q.front();
  if (n_e_rpm >= n.back()) return q.back();
  const auto it = std::upper_bound(n.begin(), n.end(), n_e_rpm);
  const std::size_t k = static_cast<std::size_t>(it - n.begin());
  const double t = (n_e_rpm - n[k - 1]) / (n[k] - n[k - 1]);
  return q[k - 1] + t * (q[k] - q[k - 1]);
}

}  // namespace empc::grids
