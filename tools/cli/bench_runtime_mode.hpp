#pragma once
// One mode's figures in `empc bench runtime` (tools/cli/cmd_runtime.cpp): what its timed replay
// measured (bench_runtime_replay.hpp), callgrind's instructions, the online steps' times, and
// how they are printed, written to JSON and checked against the goals of issue 7.
#include <cmath>
#include <nlohmann/json.hpp>
#include <string>

#include "empc/blob_format.h"
#include "empc/empc.h"
#include "tools/cli/app.hpp"
#include "tools/cli/bench_runtime_online.hpp"
#include "tools/cli/bench_runtime_replay.hpp"
#include "tools/cli/bench_runtime_sequence.hpp"
#include "tools/plot/plot.hpp"

namespace empc::cli::benchrt {

const char* mode_name(int m);

// A JSON number, or null for NaN and infinities (not measured).
nlohmann::json number_or_null(double v);

// Which steps are measured beyond the timed replay: windows of consecutive steps spread over it.
struct StepWindows {
  long online_steps = 0;     // steps timed online
  long callgrind_steps = 0;  // window steps counted by callgrind (plus the heaviest steps)
  int windows = 1;           // runs of consecutive steps they are taken in
};

// A step's static worst case in one mode, from the blob's header alone (docs/blob.md): per tree
// kind the mode descends (FB; FF MPC adds FF) and per corner, the deepest tree's levels and a
// leaf that evaluates the most laws (1 for a law leaf, the header's most lattice laws L), with
// p multiply-adds per level and nu * p per law, one comparison per level and, at a lattice leaf,
// nu * T * (L + 1) (T the header's most masks of an output: a min per law and a max per mask).
struct StaticBound {
  unsigned levels = 0, macs = 0, laws = 0, comparisons = 0;
};
StaticBound static_bound(const empc_info& info, int mode);

// One mode's figures: times, tree work, instructions and the online steps' times.
struct ModeFigures {
  int mode = 0;
  long n = 0;
  double median = 0, p99 = 0, max_ns = 0, max_best = 0, max_hot = 0, median_hot = 0;
  double levels_mean = 0, macs_mean = 0;
  unsigned levels_max = 0, macs_max = 0, trees = 1;
  double laws_mean = 0;
  unsigned laws_max = 0;
  StaticBound bound;
  long heaviest = 0;  // the step with the most multiply-adds
  double ins_mean = NAN, ins_max = NAN;
  long ins_max_step = -1;
  double online_med = NAN, online_solve_med = NAN, blocked_med = NAN, blocked_step_med = NAN;
  double blocked_p99 = NAN, blocked_max = NAN;  // (b)'s tail: its iterations are not bounded
  long blocked_warm = 0, blocked_dense = 0;
  long paper_failed = 0, blocked_failed = 0, online_count = 0;
};

// Step times, tree levels and multiply-adds of the replay, and their bounds for this blob.
void measure_steps(const Replay& rep, const empc_info& info, ModeFigures& f);
// The sorted step times (fastest of the passes, and hot in the cache) and their slowest 1 %.
void plot_distributions(const Replay& rep, int m, plot::Panel& dist, plot::Panel& tail);
// Instructions per step from callgrind: the mean over the window steps, the max over the heaviest.
void count_instructions(const std::string& blob_path, const InputSequence& seq, const Replay& rep,
                        const StepWindows& windows, ModeFigures& f);
// The online steps (a) and (b) at the window steps: their medians, (b)'s tail and failures.
void measure_online(OnlineSteps& online, const Replay& rep, const StepWindows& windows,
                    ModeFigures& f);

void print_mode(const Output& out, const ModeFigures& f, int passes, bool callgrind, bool online);
nlohmann::json mode_json(const ModeFigures& f, int passes);
// The goals of issue 7, checked on the FF MPC + FB mode's figures; each with its printed line.
nlohmann::json check_goals(const ModeFigures& f);

}  // namespace empc::cli::benchrt
