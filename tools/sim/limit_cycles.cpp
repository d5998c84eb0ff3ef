#include "tools/sim/limit_cycles.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>

#include "common/error.hpp"
#include "common/parallel.hpp"
#include "common/progress.hpp"
#include "tools/engine/engine_plant.hpp"
#include "tools/sim/loop_controller.hpp"
#include "tools/sim/metrics.hpp"
#include "tools/sim/scenario.hpp"

namespace empc::sim {

namespace {

// Room left between a steady actuator position and its stop, for the LPV gain's error (it is
// the engine's to first order) and for the transient; the calibration puts the VGT within 2
// points of its stop at most nodes, so a wider margin would leave out most of its steps.
constexpr double kActuatorMarginPct = 1.0;
// Below this fraction of the step asked for, the step is left out (it would test nothing).
constexpr double kMinStepScale = 0.1;
// |det| of the static gain below this (bar per % times fraction per %): no step is reachable.
constexpr double kSingularGain = 1e-12;

// The largest s in [0, 1] with lo <= v + s dv <= hi (v inside).
double fit_scale(double v, double dv, double lo, double hi) {
  if (dv > 0) return std::clamp((hi - v) / dv, 0.0, 1.0);
  if (dv < 0) return std::clamp((lo - v) / dv, 0.0, 1.0);
  return 1.0;
}

NodeCheck run_node(const grids::Grid& grid, const grids::GridPoint& p,
                   const std::vector<std::uint8_t>& blob, const std::string& source,
                   const engine::EngineParameters& params, const LimitCycleOptions& o,
                   Progress& progress) {
  NodeCheck c;
  c.i = p.i, c.j = p.j, c.n_e_rpm = p.n_e_rpm, c.fuel_mg = p.fuel_mg;
  // the warm-up and the judged hold both at the set-point, then the steps
  std::vector<Eigen::Vector2d> offsets(static_cast<std::size_t>(std::max(0, o.warmup_segments)),
                                       Eigen::Vector2d::Zero());
  for (const Eigen::Vector2d& s : o.steps) {
    c.steps.push_back(reachable_step(p, s));
    offsets.push_back(c.steps.back().offset);
  }
  const std::size_t parts = offsets.size() + 1;
  const Scenario sc = node_scenario(p.n_e_rpm, p.fuel_mg, o.segment_s * static_cast<double>(parts),
                                    offsets, grid.dt_s);
  engine::EnginePlant plant(params);
  const auto ctrl = make_explicit_controller(blob, source);
  LoopOptions lo;
  lo.filter = o.filter;
  c.trace = run_closed_loop(grid, plant, *ctrl, Scheme::Fb, sc, lo);
  c.trace.impl = impl_name(Impl::Explicit);
  c.trace.scenario = "node (" + std::to_string(p.i) + "," + std::to_string(p.j) + ") " +
                     std::to_string(std::lround(p.n_e_rpm)) + " rpm " +
                     std::to_string(std::lround(p.fuel_mg)) + " mg,";

  const Eigen::Vector2d range = actuator_range(grid);
  const std::size_t n = c.trace.rows.size();
  for (std::size_t part = offsets.size() - c.steps.size(); part < parts; ++part) {
    // the segments exactly as node_scenario switches them
    std::size_t a = 0, b = 0;
    while (a < n && a * parts / n < part) ++a;
    b = a;
    while (b < n && b * parts / n == part) ++b;
    Trace seg;
    seg.rows.assign(c.trace.rows.begin() + static_cast<std::ptrdiff_t>(a),
                    c.trace.rows.begin() + static_cast<std::ptrdiff_t>(b));
    c.segments.push_back(measure_oscillation(seg, grid.dt_s, range, o.oscillation));
    const Oscillation& s = c.segments.back();
    if (std::isfinite(s.egr_pct)) c.egr_pct = std::max(c.egr_pct, s.egr_pct);
    if (std::isfinite(s.vgt_pct)) c.vgt_pct = std::max(c.vgt_pct, s.vgt_pct);
  }
  c.oscillates = c.egr_pct > o.threshold_pct || c.vgt_pct > o.threshold_pct;
  const RunMetrics m = run_metrics(c.trace, EngineLimits{}, grid.dt_s, 100, range);
  c.travel_egr_pct_per_s = m.travel_egr_pct_per_s;
  c.travel_vgt_pct_per_s = m.travel_vgt_pct_per_s;
  progress.tick(
      c.oscillates ? "(" + std::to_string(p.i) + "," + std::to_string(p.j) + ") oscillates" : "");
  return c;
}

}  // namespace

ReachableStep reachable_step(const grids::GridPoint& p, const Eigen::Vector2d& step) {
  ReachableStep r;
  const Eigen::Matrix2d G = (Eigen::Matrix2d::Identity() - p.A).inverse() * p.B;
  if (!G.allFinite() || std::abs(G.determinant()) < kSingularGain) return r;
  const Eigen::Vector2d du = G.inverse() * step;
  double s = 1.0;
  for (int c = 0; c < 2; ++c)
    s = std::min(s, fit_scale(p.u_ss[c], du[c], p.u_min[c] + kActuatorMarginPct,
                              p.u_max[c] - kActuatorMarginPct));
  s = std::min(s, fit_scale(p.r[1], step[1], 0.0, 1.0));
  for (Eigen::Index k = 0; k < p.C.rows(); ++k) {
    const double slack = p.d[k] - p.C.row(k).dot(p.r), rate = p.C.row(k).dot(step);
    if (rate > 0) s = std::min(s, std::max(0.0, slack / rate));
  }
  if (s < kMinStepScale) return r;
  r.scale = s;
  r.offset = s * step;
  return r;
}

LimitCycleResult check_limit_cycles(const grids::Grid& grid, const std::vector<std::uint8_t>& blob,
                                    const std::string& source,
                                    const engine::EngineParameters& params,
                                    const LimitCycleOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  LimitCycleResult r;
  r.options = o;
  std::vector<const grids::GridPoint*> todo;
  for (const grids::GridPoint& p : grid.points) {
    r.feasible += p.feasible ? 1 : 0;
    const bool asked =
        std::find(o.nodes.begin(), o.nodes.end(), std::make_pair(p.i, p.j)) != o.nodes.end();
    if (p.feasible && (o.nodes.empty() || asked)) todo.push_back(&p);
  }
  Progress progress("limit-cycles", static_cast<long>(todo.size()), "nodes", o.quiet);
  r.nodes.resize(todo.size());
  parallel_for(
      todo.size(),
      [&](std::size_t k) {
        r.nodes[k] = run_node(grid, *todo[k], blob, source, params, o, progress);
      },
      o.threads);
  progress.finish(std::to_string(r.oscillating().size()) + " oscillating");
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

std::vector<std::pair<int, int>> parse_nodes(const std::string& text, const grids::Grid& grid,
                                             const std::string& where) {
  std::vector<std::pair<int, int>> nodes;
  std::istringstream in(text);
  std::string item;
  while (std::getline(in, item, ';')) {
    if (item.find_first_not_of(' ') == std::string::npos) continue;
    std::istringstream one(item);
    int i = -1, j = -1;
    char comma = 0;
    std::string rest;
    if (!(one >> i >> comma >> j) || comma != ',' || (one >> rest))
      throw InputError(where + ": expected nodes as 'i,j;i,j' (speed and fuel indices), got '" +
                       item + "'");
    if (i < 0 || i >= grids::kSpeeds || j < 0 || j >= grids::kFuels)
      throw InputError(where + ": node (" + item + ") is outside the grid (speed index 0.." +
                       std::to_string(grids::kSpeeds - 1) + ", fuel index 0.." +
                       std::to_string(grids::kFuels - 1) + ")");
    const grids::GridPoint& p = grid.at(i, j);
    if (!p.feasible)
      throw InputError(where + ": node (" + item + ") is infeasible" +
                       (p.note.empty() ? std::string() : " (" + p.note + ")"));
    nodes.emplace_back(i, j);
  }
  if (nodes.empty()) throw InputError(where + ": expected at least one node 'i,j'");
  return nodes;
}

}  // namespace empc::sim
