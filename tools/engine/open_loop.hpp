#pragma once
// The open-loop drive-cycle run: the plant follows the cycle's speed and fuel with the actuators
// at the cycle's nominal positions. It is the engine benchmark (real-time factor, RHS calls) and
// the test that the model stays finite and physical over a whole cycle.
#include <array>
#include <string>
#include <vector>

#include "tools/engine/engine_plant.hpp"
#include "tools/engine/whtc.hpp"

namespace empc::engine {

struct StateRange {
  double min = 1e300, max = -1e300;
};

struct OpenLoopResult {
  double simulated_s = 0, wall_s = 0, cpu_s = 0;  // cpu: this thread's CPU time
  long rhs_evaluations = 0, steps = 0, rejected_steps = 0, samples = 0;
  bool all_finite = true;
  std::array<StateRange, kStates> states;  // over every sample instant
  StateRange p_im, p_em, x_egr, W_c, lambda_O, omega_t, M_e;
  // Torque tracking of the open-loop run against the cycle's demand (non-motoring samples).
  double torque_rms_error_Nm = 0;
  double real_time_factor() const { return wall_s > 0 ? simulated_s / wall_s : 0; }
  // Simulated seconds per CPU second: the figure a shared, loaded machine does not distort.
  double cpu_real_time_factor() const { return cpu_s > 0 ? simulated_s / cpu_s : 0; }
};

// Runs `samples` samples of the cycle (0 = all) from the steady state at its first sample.
OpenLoopResult run_open_loop(EnginePlant& plant, const DriveCycle& cycle, long samples = 0);

// Physical-range check of a run: "" if fine, else what is out of range.
std::string check_physical(const OpenLoopResult& r, const EngineParameters& p);

}  // namespace empc::engine
