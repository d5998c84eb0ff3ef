#pragma once
// How much of the time below the smoke limit any air-path controller must leave: the scenario run
// with the EGR valve shut (all the cylinders' charge is fresh air) and the VGT held by a fixed
// rule, no controller at all. With EGR shut the oxygen in the cylinders is the most these
// actuators can give at a given boost, so what smoke remains is the turbocharger's lag after
// tip-ins, which only less fuel (a smoke limiter) removes.
//   "EGR shut, VGT at u_ss(rho)": the calibrated steady VGT position at each operating point;
//   "EGR shut, VGT closed": the VGT at its lower stop (the most exhaust back-pressure and turbine
//   power, so the fastest spool-up the actuator allows).
#include <string>
#include <vector>

#include "grids/grid.hpp"
#include "tools/engine/engine_parameters.hpp"
#include "tools/sim/metrics.hpp"
#include "tools/sim/scenario.hpp"

namespace empc::sim {

struct SmokeFloorRow {
  std::string rule;
  RunMetrics m;
};

std::vector<SmokeFloorRow> smoke_floor(const grids::Grid& grid,
                                       const engine::EngineParameters& params,
                                       const Scenario& scenario, const EngineLimits& limits);

}  // namespace empc::sim
