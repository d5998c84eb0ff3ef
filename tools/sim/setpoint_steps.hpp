#pragma once
// Set-point steps at a few operating points spread over the map, for the weight tuning: a drive
// cycle's set-point only moves with the operating point, so without these the tuning never sees
// how fast the loop removes a set-point error at a held operating point, and a weight set that
// all but freezes an actuator (which is cheap in travel) looks as good as one that tracks.
// At each of four feasible nodes, near a quarter and three quarters of the speed and fuel
// ranges: 2 s at the node's own set-point (arriving by a 1 s ramp from the previous node), then
// 4 s at each of the steps +-0.05 bar p_im and +-0.02 x_egr, each scaled to what the node can
// reach (tools/sim/limit_cycles.hpp, reachable_step); 72 s in all.
#include "grids/grid.hpp"
#include "tools/sim/scenario.hpp"

namespace empc::sim {

Scenario setpoint_steps(const grids::Grid& grid, double dt_s);

}  // namespace empc::sim
