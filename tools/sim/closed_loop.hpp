#pragma once
// The engine model (tools/engine) in closed loop with a controller at the grid's dt: at each
// sample k the controller gets the measured (p_im, x_egr) (plus noise, if asked), the set-point
// r_k and rho_k, and its command is held on the engine until k + 1.
#include <Eigen/Dense>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "common/progress.hpp"
#include "grids/grid.hpp"
#include "grids/grid_config.hpp"
#include "grids/plant.hpp"
#include "tools/sim/loop_controller.hpp"
#include "tools/sim/scenario.hpp"

namespace empc::sim {

// One row per sample, the CSV's columns (trace_csv): SI units where the name says so.
struct TraceRow {
  double t_s, n_e_rpm, u_delta_mg, r_p_im_Pa, r_x_egr, p_im_Pa, x_egr;
  double u_egr_pct, u_vgt_pct, u_ff_egr_pct, u_ff_vgt_pct, lambda_O, p_em_Pa;
  std::uint32_t status;
  double u_ss_vgt_pct;  // the steady VGT position u_ss(rho) (not in the CSV; for the metrics)
  double u_delta_demand_mg = NAN;  // the driver's fuel demand, before the smoke limiter (not in
                                   // the CSV; NAN: no limiter, u_delta_mg is the demand)
  double M_e_Nm = NAN;             // the engine's brake torque (not in the CSV)
  // The torque the smoke limiter withheld: the withheld fuel times the indicated torque per mg
  // (LoopOptions::torque_per_mg; not in the CSV; NAN: no limiter or no figure for the engine).
  double torque_withheld_Nm = NAN;
  // The x_egr set-point the controller was given: r_x_egr (the map's, what the errors are
  // measured against) times the EGR smoke guard's scale (LoopOptions::egr_guard); NAN: as r_x_egr.
  double r_x_egr_applied = NAN;
};

struct Trace {
  std::string scenario, scheme, impl;
  std::vector<TraceRow> rows;
  double shadow_max_du_pct = NAN;  // with LoopOptions::shadow: largest |u - u_shadow|, percent
};

struct LoopOptions {
  // Measurement noise (standard deviations, bar and fraction) on what the controller sees.
  Eigen::Vector2d noise_sd = Eigen::Vector2d::Zero();
  unsigned long noise_seed = 1;
  Progress* progress = nullptr;  // ticked once per simulated second (shared between runs)
  // A second controller that gets exactly the inputs `controller` gets, from the same start;
  // its commands do not reach the plant, they are only compared (Trace::shadow_max_du_pct). So
  // the difference between two implementations is measured without the loop amplifying it.
  LoopController* shadow = nullptr;
  // Smoke limiter (0: off; tools/sim/smoke_limiter.hpp): as an ECU limits the injected fuel by
  // the air charge, the fuel is at most what keeps lambda_O at smoke_limiter_lambda given the
  // estimated oxygen of the charge. The controller and the set-point see the fuel injected.
  double smoke_limiter_lambda = 0;
  // The indicated torque of one mg of fuel at lambda_O >= 1 [Nm/mg]
  // (engine::indicated_torque_per_mg), for TraceRow::torque_withheld_Nm; NAN: not known.
  double torque_per_mg = NAN;
  // The measurement filter between the engine and the controller
  // (tools/sim/measurement_filter.hpp; time constants 0: none). The noise is added before it,
  // as a sensor's is.
  grids::MeasurementFilterSettings filter;
  // The x_egr set-point's smoke guard (tools/sim/egr_smoke_guard.hpp; disabled by default): the
  // controller gets r_x_egr lowered as the expected lambda_O nears the smoke limit.
  grids::EgrSmokeGuardSettings egr_guard;
};

// The config's ECU functions (grids::EcuSettings: smoke limiter, measurement filter) in `o`.
void set_ecu(LoopOptions& o, const grids::EcuSettings& ecu);

// `plant`: the engine (tools/engine/engine_plant.hpp) or any other grids::Plant (tests run the
// LPV model itself). The plant starts in its steady state at rho_0 and u_ss(rho_0) (the grid's),
// the controller bumplessly at that command. InputError if the engine throws (a non-finite input).
Trace run_closed_loop(const grids::Grid& grid, grids::Plant& plant, LoopController& controller,
                      Scheme scheme, const Scenario& scenario, const LoopOptions& options = {});

// The CSV: header "t_s,n_e_rpm,u_delta_mg,r_p_im_Pa,r_x_egr,p_im_Pa,x_egr,u_egr_pct,u_vgt_pct,
// u_ff_egr_pct,u_ff_vgt_pct,lambda_O,p_em_Pa,status,r_x_egr_applied" and one row per sample
// (r_x_egr_applied: the set-point the controller got, equal to r_x_egr without the guard).
std::string trace_csv(const Trace& trace);
extern const char* const kTraceCsvHeader;

}  // namespace empc::sim
