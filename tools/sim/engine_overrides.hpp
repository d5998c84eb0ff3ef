#pragma once
// Part-to-part variation of the engine: named parameters of the mean-value model scaled by a
// factor (1.1 = +10 %), for the robustness study. The controllers stay those of the nominal grid.
#include <string>
#include <vector>

#include "tools/engine/engine_parameters.hpp"

namespace empc::sim {

struct ParameterScale {
  std::string name;  // a parameter of EngineParameters, e.g. "A_vgtmax"
  double factor = 1;
};

// The names scale_parameters accepts.
const std::vector<std::string>& scalable_parameters();

// A copy of `p` with each named parameter multiplied by its factor. InputError naming the
// parameter for an unknown name or a factor that is not finite and positive.
engine::EngineParameters scale_parameters(const engine::EngineParameters& p,
                                          const std::vector<ParameterScale>& scales);

}  // namespace empc::sim
