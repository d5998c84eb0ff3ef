#pragma once
// A seeded random transient drive over the whole operating map, for weight tuning on scenarios
// that are not the test cycle. Every 2-6 s the engine heads for a new operating point: a random
// feasible grid node moved a random part of the way towards one of its feasible neighbours, so
// every cell of the map can be visited, not only its nodes. The way there is a ramp of 0.04-1.5 s
// (from a pedal step to a slow roll-on); about one segment in ten is a fuel cut. The fuel never
// exceeds the full-load curve at the segment's speed.
#include "grids/grid.hpp"
#include "tools/sim/scenario.hpp"

namespace empc::sim {

// Same grid, seed, duration and dt: the same scenario on every machine (std::mt19937_64, with the
// draws mapped by hand, not by the library's implementation-defined distributions).
Scenario random_drive(const grids::Grid& grid, unsigned long seed, double seconds, double dt_s);

}  // namespace empc::sim
