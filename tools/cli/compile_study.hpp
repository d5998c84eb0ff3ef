#pragma once
// `empc compile --study`: the move-blocking trade-off at one grid point. For each design (number
// of move blocks 1..5, two sets of constrained steps) the FB mpQP is solved and compiled
// (regions, unique laws, tree, bytes) and its online MPC runs a fuel-step scenario with the
// point's LPV model as the plant; the closed-loop tracking cost is reported relative to the
// paper's unblocked online MPC (N free moves, state limits at every step). A second cost comes
// from the engine model in the loop (FB only, online on every node, tools/sim's steps scenario).
#include <nlohmann/json.hpp>
#include <string>

#include "grids/grid.hpp"
#include "tools/cli/compile_options.hpp"

namespace empc::cli {

struct StudyArgs {
  int point = -1;            // row-major grid index; < 0: the feasible point nearest the middle
  double time_limit_s = 60;  // per design's mpQP
  double fuel_step = 0.1;    // relative fuel step of the scenario
  int max_blocks = 5;        // designs with 1..max_blocks move blocks
  std::string output;        // Markdown table file (optional)
  std::string engine;  // engine parameters of the engine runs; empty: the grid's, else shipped
};

nlohmann::json run_compile_study(const grids::Grid& grid, const CompileSettings& base,
                                 const StudyArgs& args, std::ostream& text);

}  // namespace empc::cli
