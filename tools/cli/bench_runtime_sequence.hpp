#pragma once
// The input sequences `empc bench runtime` times the C runtime on: what the runtime's empc_step
// received at every sample of a closed-loop run (the engine model, tools/sim, with the explicit
// controller on the benched blob), or a synthetic drive-cycle-like walk for blobs without a grid.
// The sequence is replayed from its start (empc_reset_to its first command), so a replay sees the
// same states the closed loop did.
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "empc/empc.h"
#include "grids/grid.hpp"

namespace empc::cli::benchrt {

struct InputSequence {
  std::string source;         // what it is, for the report
  double u0[2] = {0.0, 0.0};  // the bumpless start command of the replay
  std::vector<empc_inputs> steps;
};

// The closed loop on the shipped engine model over `cycle_csv` (empty: the shipped WHTC) with
// the runtime on `blob` in `mode` (an empc_mode), every sample's empc_inputs recorded. Only the
// first `max_steps` samples are simulated (0: the whole cycle). InputError for a bad cycle file
// or a blob the runtime rejects.
InputSequence closed_loop_sequence(const grids::Grid& grid, const std::vector<std::uint8_t>& blob,
                                   int mode, const std::filesystem::path& cycle_csv, long max_steps,
                                   bool quiet);

// The synthetic walk over the blob's grid (and a little beyond it): rho drifts, the set-point is
// the compiled steady state with steps now and then, the measurement lags it with noise.
InputSequence synthetic_sequence(const empc_ctrl& c, long steps, int mode);

// Replay: resets `c` to the sequence's start.
void start_replay(empc_ctrl& c, const InputSequence& s);

// A binary file of the sequence (host byte order; only for the callgrind child of this run).
void save_sequence(const std::filesystem::path& path, const InputSequence& s);
InputSequence load_sequence(const std::filesystem::path& path);

}  // namespace empc::cli::benchrt
