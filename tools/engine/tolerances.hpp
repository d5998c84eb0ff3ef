#pragma once
// Tolerances the engine model's tools share (tools/engine/). Those of one algorithm live in its
// file: the fixed point in engine_model.cpp, Newton's in engine_steady.cpp, the full-load
// optimisation's in full_load.cpp, the integrator's in engine_integrator.cpp.

namespace empc::engine {

// Slack of a comparison between a value built from floating-point steps or sums (times in s,
// speeds in rpm, fuels in mg, actuator positions in %: of order 1e-2 to 1e4) and a limit or a
// breakpoint: far above the roundoff such sums accumulate (about 1e-16 relative per step) and
// far below anything the model or its inputs resolve.
inline constexpr double kRoundoffSlack = 1e-9;

}  // namespace empc::engine
