#pragma once
// Full-load holds, for the weight tuning: every speed's full-load node (its highest feasible fuel)
// held with small set-point steps, long enough after each for the oscillation detector
// (tools/sim/oscillation.hpp) to judge what is left once the loop has settled. The limit cycles
// the limit-cycle check found were all at full load, where the EGR valve sits at or near its
// closed stop and the boost near its limit, and the other training scenarios pass through those
// nodes only on the way: without these holds the tuning could not see a region whose loop
// relays against a stop (with the oscillation term of tools/sim/tuning_cost.hpp).
// Per node: a 1 s ramp from the previous node, 6 s at the node's own set-point, then 6 s at
// each of +-0.02 bar p_im and +-0.01 x_egr, each scaled to what the node can reach
// (tools/sim/limit_cycles.hpp, reachable_step); 31 s per node, 9 nodes on the shipped grid.
// The steps are two thirds of the limit-cycle check's, so the tuning is not fitted to the check's
// own set-points.
#include "grids/grid.hpp"
#include "tools/sim/scenario.hpp"

namespace empc::sim {

Scenario full_load_holds(const grids::Grid& grid, double dt_s);

}  // namespace empc::sim
