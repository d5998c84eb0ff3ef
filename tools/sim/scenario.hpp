#pragma once
// The operating-point trajectories of the closed-loop runs (paper, Sec. II-IV), sampled at the
// grid's dt. Each gives speed and fuel per step; the set-point is r(rho) from the grid unless the
// scenario holds it (mismatch).
//   steps     fuel tip-in and tip-out at 1500 rpm, then a speed ramp up and down (45 s)
//   mismatch  at 1500 rpm a fuel step 60 -> 110 mg while the set-points stay at those of 60 mg,
//             so the LUT feedforward u_ss(rho) no longer fits them (30 s)
//   whtc      the full 1800 s WHTC (tools/engine/whtc.hpp)
//   idle      fast speed ramps 600 <-> 900 rpm and fuel steps 15 <-> 60 mg near idle (40 s)
//   random    a seeded random transient drive over the whole map (tools/sim/random_drive.hpp,
//             60 s); needs the grid
//   setpoints set-point steps held at four nodes spread over the map (setpoint_steps.hpp, 72 s);
//             needs the grid
//   fullload  every speed's full-load node held with small set-point steps (full_load_holds.hpp,
//             279 s on the shipped grid); needs the grid
//   node      held at one operating point with set-point offsets (tests, explicit vs online)
#include <Eigen/Dense>
#include <filesystem>
#include <string>
#include <vector>

#include "grids/grid.hpp"
#include "tools/engine/engine_parameters.hpp"

namespace empc::sim {

struct Scenario {
  std::string name;
  double dt_s = 0.02;
  std::vector<double> n_e_rpm, fuel_mg;  // per step
  // Set-point: r(rho_k) + r_offset[k] (offset empty: none); with hold_setpoint the rho used for
  // r is rho_0 throughout.
  bool hold_setpoint = false;
  std::vector<Eigen::Vector2d> r_offset;
  double plot_seconds = 0;  // plots show the first this many seconds (0: all)
  std::size_t size() const { return n_e_rpm.size(); }
  double duration_s() const { return dt_s * static_cast<double>(size()); }
};

// The names accepted by make_scenario.
const std::vector<std::string>& scenario_names();

// What the map-wide scenarios need besides the engine: the grid (its feasible points and full-load
// curve) and a seed.
struct ScenarioContext {
  const grids::Grid* grid = nullptr;
  unsigned long seed = 1;
  double random_seconds = 60;
};

// `params`: the engine (for the WHTC's de-normalisation); `cycle_csv` empty: the shipped WHTC.
// InputError naming `where` for an unknown name, or for `random` without a grid.
Scenario make_scenario(const std::string& name, const engine::EngineParameters& params,
                       const std::filesystem::path& cycle_csv, double dt_s,
                       const std::string& where = "--scenario",
                       const ScenarioContext& context = {});

// Held at (n_e, fuel) for `seconds`, with set-point offsets `offsets` (bar, fraction) switched
// in at equal intervals (the first interval has none).
Scenario node_scenario(double n_e_rpm, double fuel_mg, double seconds,
                       const std::vector<Eigen::Vector2d>& offsets, double dt_s = 0.02);

}  // namespace empc::sim
