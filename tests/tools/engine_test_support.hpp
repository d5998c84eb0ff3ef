#pragma once
// Shared by the engine tests: the shipped parameters, loaded once.
#include "tools/engine/engine_parameters.hpp"

namespace empc::engine::test_support {

inline const EngineParameters& shipped() {
  static const EngineParameters p = load_engine_parameters(default_engine_parameter_path());
  return p;
}

}  // namespace empc::engine::test_support
