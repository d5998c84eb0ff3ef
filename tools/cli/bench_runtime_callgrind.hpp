#pragma once
// Instructions per runtime step, counted by valgrind's callgrind: a child `empc bench runtime`
// replays the sequence under callgrind and calls one marked function for each measured step;
// callgrind counts only inside it and dumps after every call, so each dump file is one step's
// instruction count (inclusive of everything empc_step does). Steps not measured run unmarked,
// so the measured steps see the same states as the timed replay.
#include <cstdint>
#include <string>
#include <vector>

#include "tools/cli/bench_runtime_sequence.hpp"

namespace empc::cli::benchrt {

struct StepInstructions {
  std::vector<long> index;           // the measured steps (sequence indices, increasing)
  std::vector<double> instructions;  // one count per measured step
};

// Runs the child under valgrind on `blob_path` and `seq`. InputError/Exit when valgrind is
// missing or fails.
StepInstructions callgrind_steps(const std::string& blob_path, const InputSequence& seq,
                                 std::vector<long> measured);

// The child's work (hidden options --replay FILE --measure FILE).
void replay_measured(const std::vector<std::uint8_t>& blob, const std::string& sequence_file,
                     const std::string& measure_file);

bool valgrind_available();

}  // namespace empc::cli::benchrt
