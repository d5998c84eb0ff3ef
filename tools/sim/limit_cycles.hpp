#pragma once
// The limit-cycle check (issue 16, item 3): every feasible grid node held with the explicit FB
// controller on the engine model, through small set-point steps the node can reach, and the
// oscillation left in each actuator once the loop had time to settle.
//
// Per node the run has segments of `segment_s`: first `warmup_segments` at the node's own
// set-point that are not judged, then one more at the set-point, then r + dr for each step dr of
// `steps` (each scaled down to what the node can reach, see reachable_step). The warm-up is there
// because the engine starts at its own equilibrium under the node's u_ss: on the engine the grid
// was identified on that is the set-point, but on a variant (a weaker turbine) it can lie 0.6 bar
// away, and the loop's first move from there is a transient, not a limit cycle. In every judged
// segment the oscillation detector (tools/sim/oscillation.hpp) judges the samples from
// `oscillation.still_s` after the segment's start; the node oscillates when an actuator's
// amplitude exceeds `threshold_pct` of its travel range in any segment.
#include <Eigen/Dense>
#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "grids/grid.hpp"
#include "tools/engine/engine_parameters.hpp"
#include "tools/sim/closed_loop.hpp"
#include "tools/sim/oscillation.hpp"

namespace empc::sim {

struct LimitCycleOptions {
  double segment_s = 10;       // each set-point held this long
  int warmup_segments = 1;     // segments at the set-point first, not judged
  double threshold_pct = 0.5;  // amplitude above it, percent of travel: the node oscillates
  // The set-point steps (bar, fraction), one segment each, before scaling to what is reachable.
  std::vector<Eigen::Vector2d> steps = {{0.03, 0}, {-0.03, 0}, {0, 0.015}, {0, -0.015}};
  OscillationOptions oscillation;          // 1 s moving average, judged after 3 s
  std::vector<std::pair<int, int>> nodes;  // (speed, fuel) indices; empty: every feasible node
  // The measurement filter between engine and controller (LoopOptions::filter): the loop checked
  // is the one the study runs (the CLI takes the grid config's ecu.measurement_filter).
  grids::MeasurementFilterSettings filter;
  bool quiet = false;    // progress on stderr
  unsigned threads = 0;  // 0: default_threads()
};

// A set-point step as the node can take it: `offset` = scale * the step asked for.
struct ReachableStep {
  Eigen::Vector2d offset = Eigen::Vector2d::Zero();
  double scale = 0;  // 1: as asked; 0: left out (no fraction of it is reachable)
};

// Scales `step` so that the node's static gain (I - A)^-1 B says the steady actuator positions
// stay inside [u_min, u_max] with a margin, and the set-point stays inside the state limits
// C x <= d and x_egr >= 0. Below a tenth of the step it is left out.
ReachableStep reachable_step(const grids::GridPoint& node, const Eigen::Vector2d& step);

struct NodeCheck {
  int i = 0, j = 0;  // speed index, fuel index
  double n_e_rpm = 0, fuel_mg = 0;
  std::vector<ReachableStep> steps;   // per step segment (the first segment holds r)
  std::vector<Oscillation> segments;  // per segment: the hold, then the steps
  double egr_pct = 0, vgt_pct = 0;    // largest amplitude over the segments, % of travel
  double travel_egr_pct_per_s = 0, travel_vgt_pct_per_s = 0;
  bool oscillates = false;
  Trace trace;  // the run (kept for the worst node's plot)
};

struct LimitCycleResult {
  std::vector<NodeCheck> nodes;  // in grid order
  int feasible = 0;              // feasible nodes of the grid
  LimitCycleOptions options;
  double seconds = 0;              // wall time
  std::vector<std::string> files;  // written, relative to the output folder
  std::vector<const NodeCheck*> oscillating() const;
  const NodeCheck* worst() const;  // the node of the largest amplitude (either actuator)
  nlohmann::json to_json() const;
  std::string markdown() const;
};

LimitCycleResult check_limit_cycles(const grids::Grid& grid, const std::vector<std::uint8_t>& blob,
                                    const std::string& blob_source,
                                    const engine::EngineParameters& params,
                                    const LimitCycleOptions& options);

// "i,j;i,j;...": grid node indices. InputError naming `where` for a malformed list, a node
// outside the grid or an infeasible node.
std::vector<std::pair<int, int>> parse_nodes(const std::string& text, const grids::Grid& grid,
                                             const std::string& where);

// The table (limit_cycles.md, .json), the heat maps of both amplitudes over the grid
// (limit_cycles.png) and the worst node's run (limit_cycles_worst.csv, .png) into `dir`;
// the names go to result.files.
void write_limit_cycles(const std::filesystem::path& dir, const grids::Grid& grid,
                        LimitCycleResult& result, bool plots = true);

}  // namespace empc::sim
