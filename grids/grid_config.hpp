#pragma once
// What `empc grid build` is told: the grid axes, the full-load curve, the calibration targets, the
// excitation used for identification, the engine limits and the tuning regions. Read from a JSON
// config (data/config/grid.json is the documented default; docs/grid.md explains every field).
#include <Eigen/Dense>
#include <filesystem>
#include <string>
#include <vector>

#include "grids/tuning_regions.hpp"

namespace empc::grids {

// The grid is fixed at 9 speeds x 11 fuel values (the paper's 99 points); the loader rejects
// anything else so that every consumer can rely on it.
constexpr int kSpeeds = 9;
constexpr int kFuels = 11;
constexpr int kPoints = kSpeeds * kFuels;

// Steady-state calibration: which (u_egr, u_vgt) a calibration engineer would pick at a point.
// Maximise x_egr minus a small price on pumping loss, subject to the smoke limit with a margin,
// a pumping-loss bound, a turbo-speed bound, an exhaust-pressure bound and an EGR-rate cap.
struct CalibrationSettings {
  double lambda_target = 1.45;  // lambda_O >= this at the set-point (smoke limit + margin)
  // Near full load the margin cannot be kept; a point is then calibrated with this smaller one
  // (still above LimitSettings::lambda_min) and says so in its note.
  double lambda_target_full_load = 1.25;
  double dp_pump_max_bar = 0.8;  // p_em - p_im <= this
  // Minimum EGR driving pressure where EGR is used: p_em - p_im >= this whenever the valve is
  // open (phased in over the first kEgrOpenPct of valve travel, grids/calibration.hpp). Near
  // p_im / p_em = 1 the EGR flow hangs on a pressure difference that a small VGT move changes by
  // its own size (Psi_egr is steepest there and clamped to zero beyond), so a set-point there is
  // strongly nonlinear. 0 = no such bound.
  double dp_egr_min_bar = 0;
  double omega_t_max_rad_s = 20000;  // turbo speed bound (about 191 000 rpm)
  double p_em_max_bar = 3.5;         // exhaust manifold pressure bound
  double x_egr_max = 0.35;           // EGR-rate cap of the calibration
  // Boost: the set-point keeps p_im_margin_bar below the MPC's own state limit p_im_max_bar
  // (limits.p_im_max_bar, copied by the loader; 0 = no bound). A set-point on or above the
  // limit the MPC enforces leaves the loop between tracking and the constraint, and it
  // limit-cycles there (the full-load nodes at 1438-1812 rpm had p_im set-points of 3.26-3.33
  // bar against a 3.2 bar limit).
  double p_im_max_bar = 0, p_im_margin_bar = 0.1;
  // EGR worth controlling: where the best steady state within the constraints has x_egr below
  // this, the point is calibrated with the EGR valve shut (at its lower stop, x_egr = 0) and the
  // VGT alone keeps its margin. A few per cent of EGR at a valve a point or two from its stop
  // buys nothing and leaves the feedback a valve it cannot close (0 = never).
  double x_egr_min = 0;
  double pump_weight = 0.05;   // objective: -x_egr + pump_weight (p_em - p_im)[bar] ...
  double valve_weight = 0.01;  // ... + valve_weight u_egr/100: the least valve for the same EGR
  // The actuators' stops (actuators.u_min_pct / u_max_pct, copied by the loader) and the
  // distance the steady positions keep from each of them, in % of travel: a set-point at a stop
  // leaves the feedback no authority in one direction (the VGT at its closed stop cannot raise
  // boost on a tip-in). The search box is [u_min + margin, u_max - margin].
  Eigen::Vector2d u_min{0, 20}, u_max{100, 100};
  Eigen::Vector2d margin{10, 10};
  // Where no steady state inside the margins meets the constraints (the smoke limit at high
  // load, say), the margin becomes a penalty and the box widens to this least margin; the point
  // then names the constraint that forced it. A point that cannot meet even this least margin,
  // but could with none, is a config error (grid build stops and names point and bound).
  Eigen::Vector2d margin_min{0, 0};
  // Penalty on a margin shortfall s (%, each side) per actuator: margin_weight (s / 10 %)^2, in
  // the objective's units (x_egr fraction). Large, so that only the hard constraints shrink a
  // margin; one weight per actuator says whose authority matters more where both cannot be kept.
  Eigen::Vector2d margin_weight{10, 10};
  // Smooth maps by continuation: each point (fuel rising at a speed) pays smooth_weight
  // ||(u - u_prev) / travel||^2 for moving away from the previous point's u_ss, so that flat
  // ridges of the objective do not make u_ss jump between neighbours. 0 = none.
  double smooth_weight = 0.5;
  Eigen::Vector2d u_start{30, 60};  // first guess (later points warm-start from a neighbour)
  int max_evals = 160;              // steady-state evaluations per start
  int scan = 7;  // a scan x scan lattice over the box picks one more start (0 = none)
};

// Identification experiment at one point: multi-level random holds on u_egr, u_vgt and fuel around
// the steady state, sampled at dt; the first train_s seconds identify, the rest validate.
struct ExcitationSettings {
  double train_s = 120, valid_s = 60;
  // How long each level is held (uniform). The longest hold covers the settling time of the
  // slowest mode, the turbo's (p_im time constant up to ~2.5 s at low speed and high fuel):
  // holds shorter than that never show the static gains, and the free-run model drifts.
  double hold_min_s = 0.3, hold_max_s = 8;
  double amp_egr_pct = 4, amp_vgt_pct = 4;  // largest deviation of each actuator, %
  double amp_fuel_rel = 0.04;               // largest fuel deviation, fraction of the point's fuel
  int levels = 5;                           // levels evenly spread over [-amp, amp]
  unsigned seed = 20220830;                 // base seed; each point mixes in its index
  // Weight of the static-gain prior in the output-error identification (GainPrior::weight in
  // grids/identification.hpp; 0 = none).
  double gain_prior_weight = 0;
};

// Engine limits that become C x <= d at every point (model units).
struct LimitSettings {
  double lambda_min = 1.2;    // smoke limit
  double p_im_max_bar = 3.2;  // boost limit
};

// Set-point management in the closed loop (not used by grid build; the study reads it from the
// config a grid was built with, tools/sim/egr_smoke_guard.hpp). As an ECU lowers its EGR demand
// when the air charge runs short, the x_egr set-point given to the FB MPC is the map's r_x_egr
// times a scale that falls linearly from 1 at lambda_full to 0 at lambda_zero of the expected
// lambda_O (the current charge with the fuel about to be injected), so the EGR valve closes
// before the smoke limit rather than after. The scale falls at once and rises at most
// recover_per_s per second, so the EGR does not come back while the turbo is still spooling.
struct EgrSmokeGuardSettings {
  bool enabled = false;
  double lambda_full = 1.4;    // at or above it the map's r_x_egr
  double lambda_zero = 1.2;    // at or below it r_x_egr = 0
  double recover_per_s = 1.0;  // largest rise of the scale per second
};

struct SetpointSettings {
  EgrSmokeGuardSettings egr_smoke_guard;
};

// The ECU functions around the air-path controller in the closed loop (not used by grid build;
// the study, the tuning and the limit-cycle check read them from the config a grid was built
// with, tools/sim/closed_loop.hpp). Section `ecu` of the config.
//
// Smoke limiter: as an ECU limits the injected fuel by the air charge, the fuel is at most what
// gives lambda_O = lambda_min at the cylinders' present oxygen flow (the driver loses torque
// instead of the engine smoking).
struct SmokeLimiterSettings {
  bool enabled = false;
  double lambda_min = 1.25;  // the fuel is cut back to keep lambda_O at or above this
};

// Measurement filter: a first-order low-pass on each measured state before the controller
// (sensor noise otherwise goes straight to the actuators through the FB MPC's gain). Time
// constants in seconds; 0 passes the measurement through.
struct MeasurementFilterSettings {
  double tau_p_im_s = 0;
  double tau_x_egr_s = 0;
};

struct EcuSettings {
  SmokeLimiterSettings smoke_limiter;
  MeasurementFilterSettings measurement_filter;
};

struct GridConfig {
  std::string source;  // file it came from (or "defaults")
  double dt_s = 0.02;
  std::vector<double> n_e_rpm;  // kSpeeds nodes, increasing
  std::vector<double> fuel_mg;  // kFuels nodes, increasing
  // Full-load curve: fuel limit (mg) at speeds (rpm), linear in between, clamped at the ends.
  std::vector<double> full_load_n_e_rpm, full_load_fuel_mg;
  Eigen::Vector2d u_min{0, 20}, u_max{100, 100};  // actuator limits given to the MPCs, %
  CalibrationSettings calibration;
  ExcitationSettings excitation;
  LimitSettings limits;
  SetpointSettings setpoint;
  EcuSettings ecu;
  TuningConfig tuning;
};

// Reads and validates a config; every key is required (the file is the one place the values live).
// Throws InputError naming file and key.
GridConfig load_grid_config(const std::filesystem::path& path);

// The full-load fuel (mg) at a speed, from the config's curve.
double full_load_fuel(const GridConfig& config, double n_e_rpm);

}  // namespace empc::grids
