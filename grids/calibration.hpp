#pragma once
// Steady-state calibration of one operating point: the set-point x_ss = (p_im, x_egr) and the
// look-up feedforward u_ss = (u_egr, u_vgt) that a calibration engineer would choose, found with
// NLopt (COBYLA, derivative-free, because each evaluation is a steady-state solve of the engine).
//
//   maximise   x_egr - pump_weight (p_em - p_im)/1e5 - valve_weight u_egr/100
//   subject to lambda_O >= lambda_target            (smoke limit lambda_min plus a margin;
//                                                     a smaller margin near full load)
//              p_em - p_im <= dp_pump_max          (pumping loss, i.e. fuel consumption)
//              omega_t <= omega_t_max, p_em <= p_em_max, x_egr <= x_egr_max
//              min(1, u_egr / 5 %) (dp_egr_min - (p_em - p_im)) <= 0   (EGR driving pressure)
//              u_min + margin <= (u_egr, u_vgt) <= u_max - margin   (authority both ways)
//
// Much EGR lowers NOx; the smoke limit bounds it at high load, the EGR cap at low load; the
// pumping price picks the most open VGT and the valve price the least EGR valve opening among
// otherwise equal points (the EGR flow saturates with valve opening, so without it u_egr would
// wander along a flat ridge). A point may also pay smooth_weight ||(u - anchor) / travel||^2 for
// leaving an anchor (the previous point's u_ss): continuation that keeps the maps smooth.
//
// Attempts, in order, until one is feasible: (1) lambda_target with the margins as bounds, (2)
// lambda_target_full_load likewise, (3) lambda_target_full_load with the margins as a penalty
// inside [u_min + margin_min, u_max - margin_min]. Attempt (3) is where the engine's physics
// forces a set-point nearer a stop; the result's note names the constraint that did. Starts of
// each attempt: the warm point, the best point of a coarse lattice, a configured guess and EGR
// closed; the best feasible point of all runs wins.
#include <Eigen/Dense>
#include <string>

#include "grids/grid_config.hpp"
#include "grids/plant.hpp"

namespace empc::grids {

struct CalibrationResult {
  bool feasible = false;     // a sampled steady state met every constraint (within 1e-4)
  Eigen::Vector2d u{0, 0};   // (u_egr, u_vgt) %, the best feasible (else least violating) point
  SteadyState steady;        // the engine's steady state at u
  double max_violation = 0;  // of the normalised constraints at u (<= 0 when feasible)
  int evaluations = 0;       // steady-state solves used
  double lambda_target = 0;  // the smoke-limit target used (lambda_target or the full-load one)
  std::string note;          // why a point is infeasible, or which margin was reduced and why
  // Distance of u from the nearer stop per actuator (%), and whether it is below the configured
  // margin (attempt 3 above).
  Eigen::Vector2d margin{0, 0};
  bool margin_forced = false;
  // Set when no steady state meets margin_min but one meets the constraints with no margin at
  // all: the config asks for more than the engine can give (the caller reports it as an error).
  std::string margin_error;
};

// Distance of u from the nearer of its two stops, per actuator (%).
Eigen::Vector2d stop_margin(const Eigen::Vector2d& u, const CalibrationSettings& s);

// `warm` (may be null) is tried first; `anchor` (may be null) is the point the smoothness term
// pulls towards. Thread-safe if `model.steady` is.
CalibrationResult calibrate_point(const SteadyStateModel& model, double n_e_rpm, double fuel_mg,
                                  const CalibrationSettings& settings,
                                  const Eigen::Vector2d* warm = nullptr,
                                  const Eigen::Vector2d* anchor = nullptr);

// The calibration's objective (minimised): -x_egr + pump_weight dp[bar] + valve_weight u_egr/100.
double calibration_objective(const PlantOutputs& y, const Eigen::Vector2d& u,
                             const CalibrationSettings& s);

// The normalised constraint values g(y) <= 0 of the calibration, in the order above (7 entries;
// entry 5 is the EGR driving pressure, -1 when dp_egr_min_bar is 0; entry 6 the boost bound
// p_im <= p_im_max_bar - p_im_margin_bar in bar, -1 when p_im_max_bar is 0).
Eigen::VectorXd calibration_constraints(const PlantOutputs& y, double u_egr_pct,
                                        const CalibrationSettings& s);

// Valve travel (%) over which the EGR driving-pressure bound is phased in: at u_egr = 0 it does
// not apply, from this opening on it is p_em - p_im >= dp_egr_min_bar in full.
constexpr double kEgrOpenPct = 5.0;

}  // namespace empc::grids
