#pragma once
// The training set of the weight tuning: closed-loop scenarios the tuning may look at. The WHTC is
// the test cycle and is refused, so the figures reported on it come from a scenario the weights
// never saw. Default: steps, mismatch, idle, the seeded random drive over the whole map, the
// set-point steps at four nodes and the full-load holds.
#include <string>
#include <vector>

#include "grids/grid.hpp"
#include "tools/engine/engine_parameters.hpp"
#include "tools/sim/scenario.hpp"

namespace empc::sim {

const std::vector<std::string>& default_training_names();

// InputError naming `where` for an unknown name, a repeat, or "whtc".
std::vector<Scenario> training_set(const std::vector<std::string>& names, const grids::Grid& grid,
                                   const engine::EngineParameters& params, unsigned long seed,
                                   const std::string& where = "--train");

}  // namespace empc::sim
