#include "tools/cli/compile_study.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <ostream>
#include <sstream>

#include "common/atomic_file.hpp"
#include "common/error.hpp"
#include "explicit/blocking_study.hpp"
#include "explicit/mpc_mpqp.hpp"
#include "explicit/tree.hpp"
#include "mpqp/solver.hpp"
#include "tools/engine/engine_plant.hpp"
#include "tools/sim/closed_loop.hpp"
#include "tools/sim/metrics.hpp"
#include "tools/sim/online_grid.hpp"

namespace empc::cli {
namespace {

// Tree nodes per design at most: about 4.4 MB in float32 for this one controller, what the
// whole grid's 208 controllers may take, so a design beyond it is out either way.
constexpr long kStudyTreeBudget = 100000;

int middle_point(const grids::Grid& g) {
  int best = -1;
  double best_d = INFINITY;
  const double ci = 0.5 * (static_cast<double>(g.n_e_rpm.size()) - 1);
  const double cj = 0.5 * (static_cast<double>(g.fuel_mg.size()) - 1);
  for (int k = 0; k < static_cast<int>(g.points.size()); ++k) {
    const grids::GridPoint& p = g.points[static_cast<std::size_t>(k)];
    const double d = std::hypot(p.i - ci, p.j - cj);
    if (p.feasible && d < best_d) best = k, best_d = d;
  }
  if (best < 0) throw InputError("grid: key 'points': expected a feasible point for the study");
  return best;
}

// Constant set-point, a fuel step of `rel` times the point's fuel after 0.5 s, 6 s in all: the
// step enters the LPV plant as B_f * dw, unknown to the controllers (integral action rejects it).
expl::PointLoopScenario fuel_step(const grids::GridPoint& p, const expl::PointModel& m,
                                  double rel) {
  expl::PointLoopScenario sc;
  const int steps = 300, t_step = 25;
  sc.x0 = m.x_ss;
  sc.u0 = m.u_ss;
  sc.r.assign(steps, m.x_ss);
  sc.w.assign(steps, Eigen::Vector2d::Zero());
  for (int k = t_step; k < steps; ++k) sc.w[static_cast<std::size_t>(k)] = p.B_f * rel * p.fuel_mg;
  return sc;
}

// The FB MPC alone in closed loop with the engine model (tools/sim's `steps` scenario: fuel
// tip-in and tip-out, speed ramps), online with `design` on every grid node, or the paper's
// unblocked MPC when `unblocked`. The engine has what the LPV model lacks (actuator dead
// times, nonlinearity), which is where a coarse blocking shows.
sim::RunMetrics engine_run(const grids::Grid& grid, const engine::EngineParameters& params,
                           const expl::FormulationOptions& f, bool unblocked) {
  const sim::OnlineGrid g = sim::build_online_grid(grid, f);
  auto ctrl =
      sim::make_online_controller(g, unblocked ? sim::Impl::OnlineUnblocked : sim::Impl::Online);
  engine::EnginePlant plant(params);
  const sim::Scenario sc = sim::make_scenario("steps", params, {}, grid.dt_s);
  const sim::Trace t = sim::run_closed_loop(grid, plant, *ctrl, sim::Scheme::Fb, sc);
  return sim::run_metrics(t, sim::EngineLimits{}, sc.dt_s);
}

// Relative tracking cost on the engine: the mean of the two outputs' mean-error ratios, - 1.
double engine_relative_cost(const sim::RunMetrics& m, const sim::RunMetrics& ref) {
  return 0.5 * (m.e_p_im_bar / ref.e_p_im_bar + m.e_x_egr / ref.e_x_egr) - 1;
}

}  // namespace

nlohmann::json run_compile_study(const grids::Grid& grid, const CompileSettings& base,
                                 const StudyArgs& a, std::ostream& text) {
  const int index = a.point >= 0 ? a.point : middle_point(grid);
  if (index >= static_cast<int>(grid.points.size()))
    throw InputError("option --study-point: expected an index below " +
                     std::to_string(grid.points.size()));
  const grids::GridPoint& gp = grid.points[static_cast<std::size_t>(index)];
  std::vector<std::vector<int>> block_sets = {
      {1}, {1, 2}, {1, 2, 4}, {1, 2, 4, 8}, {1, 2, 4, 8, 16}};
  block_sets.resize(static_cast<std::size_t>(std::clamp(a.max_blocks, 1, 5)));
  const std::vector<std::vector<int>> step_sets = {base.steps, {1, 5, 25}};
  std::vector<expl::MpcDesign> designs;
  for (const auto& steps : step_sets)
    for (const auto& blocks : block_sets) {
      expl::MpcDesign d;
      d.N = base.horizon;
      d.blocking.lengths = blocks;
      for (int s : steps)
        if (s <= base.horizon) d.constrained_steps.push_back(s);
      designs.push_back(d);
    }
  expl::CompileOptions o = compile_options(base);
  const expl::PointModel model = expl::point_model(grid, index, 0, o.formulation);
  text << "blocking study at " << model.name << ": fuel step of " << 100 * a.fuel_step
       << " %, LPV model as the plant; cost relative to the unblocked online MPC\n";
  const std::vector<expl::BlockingStudyRow> rows =
      expl::blocking_study(model, designs, fuel_step(gp, model, a.fuel_step), false);

  // the engine the grid was built from (its provenance), unless the user names one
  std::filesystem::path engine_file = a.engine;
  if (engine_file.empty() && grid.provenance.is_object() && grid.provenance.contains("engine") &&
      grid.provenance["engine"].is_string() &&
      std::filesystem::is_regular_file(grid.provenance["engine"].get<std::string>()))
    engine_file = grid.provenance["engine"].get<std::string>();
  if (engine_file.empty()) engine_file = engine::default_engine_parameter_path();
  const engine::EngineParameters params = engine::load_engine_parameters(engine_file);
  text << "engine runs on " << engine_file.string() << "\n";
  const sim::RunMetrics engine_ref = engine_run(grid, params, o.formulation, true);

  std::ostringstream md;
  md << "| design | n | m | regions | unique laws | tree nodes | depth | bytes (f32) | solve s | "
        "cost vs unblocked (LPV plant, fuel step) | cost vs unblocked (engine, steps) |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|\n";
  char line[480];
  std::snprintf(line, sizeof line,
                "| %s (online only) | %d | %d | | | | | | | reference | reference: e_p_im %.4f "
                "bar, e_x_egr %.4f |\n",
                rows[0].label.c_str(), rows[0].n, rows[0].m, engine_ref.e_p_im_bar,
                engine_ref.e_x_egr);
  md << line;
  nlohmann::json out = nlohmann::json::array();
  for (std::size_t k = 0; k < designs.size(); ++k) {
    const expl::BlockingStudyRow& row = rows[k + 1];
    expl::PointModel m = model;
    m.design = designs[k];
    const mpqp::Problem q = expl::build_fb_mpqp(m, m.design).problem;
    mpqp::SolverOptions so;
    so.time_limit = a.time_limit_s;
    so.threads = base.threads;
    mpqp::SolverStats st;
    const mpqp::Partition part = mpqp::solve_mpqp(q, so, &st);
    expl::TreeOptions to;
    to.threads = base.threads;
    to.max_nodes = kStudyTreeBudget;
    const expl::TreeBuild tb = expl::compile_explicit(part, 2, {}, to);
    expl::FormulationOptions f = o.formulation;
    f.design = designs[k];
    const sim::RunMetrics em = engine_run(grid, params, f, false);
    const double engine_cost = engine_relative_cost(em, engine_ref);
    const char* over = tb.stats.truncated ? ">= " : "";
    std::snprintf(line, sizeof line,
                  "| %s | %d | %d | %s%zu | %d | %s%d | %d | %s%zu | %.1f | %+.2f %% | %+.1f %% "
                  "(e_p_im %.4f, e_x_egr %.4f) |\n",
                  row.label.c_str(), row.n, row.m, st.complete ? "" : ">= ", part.regions.size(),
                  tb.stats.unique_laws, over, tb.stats.nodes, tb.stats.depth, over,
                  tb.stats.bytes_float32, st.seconds, 100 * row.relative_cost, 100 * engine_cost,
                  em.e_p_im_bar, em.e_x_egr);
    md << line;
    text << line;
    out.push_back({{"design", row.label},
                   {"blocks", designs[k].blocking.lengths},
                   {"steps", designs[k].constrained_steps},
                   {"n", row.n},
                   {"m", row.m},
                   {"regions", part.regions.size()},
                   {"complete", st.complete},
                   {"unique_laws", tb.stats.unique_laws},
                   {"tree_nodes", tb.stats.nodes},
                   {"tree_truncated", tb.stats.truncated},
                   {"depth", tb.stats.depth},
                   {"bytes_float32", tb.stats.bytes_float32},
                   {"solve_seconds", st.seconds},
                   {"tracking_cost", row.tracking_cost},
                   {"relative_cost", row.relative_cost},
                   {"engine_e_p_im_bar", em.e_p_im_bar},
                   {"engine_e_x_egr", em.e_x_egr},
                   {"engine_relative_cost", engine_cost},
                   {"failures", row.failures}});
  }
  if (!a.output.empty()) write_file_atomic(a.output, md.str());
  return {{"point", index},
          {"name", model.name},
          {"fuel_step", a.fuel_step},
          {"unblocked_cost", rows[0].tracking_cost},
          {"engine_unblocked",
           {{"e_p_im_bar", engine_ref.e_p_im_bar}, {"e_x_egr", engine_ref.e_x_egr}}},
          {"designs", out}};
}

}  // namespace empc::cli
