#pragma once
// Time series of the plant's inputs and outputs at the sample instants, and their CSV form
// (columns t_s, n_e_rpm, u_delta_mg, u_egr_pct, u_vgt_pct, p_im_Pa, p_em_Pa, x_egr, W_c_kg_s,
// W_egr_kg_s, lambda_O, omega_t_rad_s, M_e_Nm).
#include <filesystem>
#include <string>
#include <vector>

#include "grids/plant.hpp"

namespace empc::engine {

struct TraceRow {
  double t_s = 0;
  grids::PlantInputs u;
  grids::PlantOutputs y;
};

// A step experiment: from the steady state of `from`, hold it until `at_s`, then hold `to` until
// `seconds`. Rows every `dt_s`, starting with t = 0 (the steady state).
struct StepSpec {
  grids::PlantInputs from, to;
  double at_s = 1, seconds = 10, dt_s = 0.02;
};
std::vector<TraceRow> run_step(grids::Plant& plant, const StepSpec& spec);

std::string trace_csv(const std::vector<TraceRow>& rows);
void write_trace_csv(const std::filesystem::path& path, const std::vector<TraceRow>& rows);
// A PNG of the trace: inputs, pressures, flows, x_egr and lambda, turbo speed and torque.
void plot_trace(const std::filesystem::path& png, const std::string& title,
                const std::vector<TraceRow>& rows);

}  // namespace empc::engine
