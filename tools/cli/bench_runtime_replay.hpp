#pragma once
// The timed replays of `empc bench runtime` (tools/cli/cmd_runtime.cpp): the C runtime's steps
// over an input sequence, pass after pass and hot in the cache, and the same steps done online
// ((a) the paper's MPC, (b) the blob's blocked QP; tools/cli/bench_runtime_online.hpp).
#include <chrono>
#include <cstdint>
#include <vector>

#include "empc/empc.h"
#include "tools/cli/bench_runtime_online.hpp"
#include "tools/cli/bench_runtime_sequence.hpp"

namespace empc::cli::benchrt {

// The q-quantile (0 <= q <= 1) of v, the nearest rank; NaN when v is empty.
double percentile(std::vector<double> v, double q);

double ns_between(std::chrono::steady_clock::time_point a, std::chrono::steady_clock::time_point b);

// `count` steps in `windows` runs of consecutive steps, spread evenly over [0, n).
std::vector<long> window_steps(long n, long count, int windows);

struct Replay {
  std::vector<RuntimeStep> steps;  // inputs and the state before each step
  std::vector<empc_outputs> out;
  std::vector<double> ns;       // every pass's time of every step
  std::vector<double> best_ns;  // per step, the fastest of the passes
  std::vector<double> hot_ns;   // per step, the fastest of five runs in a row (hot cache)
};

// Replays the sequence `passes` times (after one untimed pass to warm the caches), timing each
// step; the first pass also records the state before every step for the online comparisons.
Replay time_replay(const std::vector<std::uint8_t>& blob, const InputSequence& seq, int passes);

struct OnlineTimes {
  std::vector<double> paper_ns, paper_solve_ns, blocked_ns, blocked_step_ns;
  long paper_failed = 0, blocked_failed = 0;
  long blocked_warm = 0, blocked_dense = 0;  // (b)'s solves by route in the timed pass
};

// (a) and then (b) at the given steps of the replay (see the .cpp for why in that order).
OnlineTimes time_online(OnlineSteps& online, const Replay& rep, const std::vector<long>& steps);

}  // namespace empc::cli::benchrt
