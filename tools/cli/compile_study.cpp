#include "tools/cli/compile_study.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <ostream>
#include <sstream>

#include "common/atomic_file.hpp"
#include "common/error.hpp"
#include "explicit/formulate/blocking_study.hpp"
#include "explicit/formulate/mpc_mpqp.hpp"
#include "explicit/locate/tree.hpp"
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

// The designs the study compares: each set of constrained steps (the base's and {1, 5, 25}) with
// 1 .. max_blocks move blocks of lengths 1, 2, 4, 8, 16.
std::vector<expl::MpcDesign> study_designs(const CompileSettings& base, int max_blocks) {
  std::vector<std::vector<int>> block_sets = {
      {1}, {1, 2}, {1, 2, 4}, {1, 2, 4, 8}, {1, 2, 4, 8, 16}};
  block_sets.resize(static_cast<std::size_t>(std::clamp(max_blocks, 1, 5)));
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
  return designs;
}

// The engine the grid was built from (its provenance), unless the user names one; else the
// shipped one.
std::filesystem::path study_engine_file(const grids::Grid& grid, const std::string& named) {
  std::filesystem::path engine_file = named;
  if (engine_file.empty() && grid.provenance.is_object() && grid.provenance.contains("engine") &&
      grid.provenance["engine"].is_string() &&
      std::filesystem::is_regular_file(grid.provenance["engine"].get<std::string>()))
    engine_file = grid.provenance["engine"].get<std::string>();
  if (engine_file.empty()) engine_file = engine::default_engine_parameter_path();
  return engine_file;
}

// One design compiled (its FB mpQP solved, reduced and put in a tree) and run on the engine.
struct DesignFigures {
  mpqp::SolverStats solve;
  std::size_t regions = 0;
  expl::TreeStats tree;
  sim::RunMetrics engine;
  double engine_cost = 0;  // engine_relative_cost against the unblocked online MPC
};

DesignFigures measure_design(const grids::Grid& grid, const engine::EngineParameters& params,
                             const expl::PointModel& model, const expl::FormulationOptions& base_f,
                             const expl::MpcDesign& design, const sim::RunMetrics& engine_ref,
                             double time_limit_s, unsigned threads) {
  DesignFigures r;
  expl::PointModel m = model;
  m.design = design;
  const mpqp::Problem q = expl::build_fb_mpqp(m, m.design).problem;
  mpqp::SolverOptions so;
  so.time_limit = time_limit_s;
  so.threads = threads;
  const mpqp::Partition part = mpqp::solve_mpqp(q, so, &r.solve);
  r.regions = part.regions.size();
  expl::TreeOptions to;
  to.threads = threads;
  to.max_nodes = kStudyTreeBudget;
  r.tree = expl::compile_explicit(part, 2, {}, to).stats;
  expl::FormulationOptions f = base_f;
  f.design = design;
  r.engine = engine_run(grid, params, f, false);
  r.engine_cost = engine_relative_cost(r.engine, engine_ref);
  return r;
}

std::string design_line(const expl::BlockingStudyRow& row, const DesignFigures& d) {
  char line[480];
  const char* over = d.tree.truncated ? ">= " : "";
  std::snprintf(line, sizeof line,
                "| %s | %d | %d | %s%zu | %d | %s%d | %d | %s%zu | %.1f | %+.2f %% | %+.1f %% "
                "(e_p_im %.4f, e_x_egr %.4f) |\n",
                row.label.c_str(), row.n, row.m, d.solve.complete ? "" : ">= ", d.regions,
                d.tree.unique_laws, over, d.tree.nodes, d.tree.depth, over, d.tree.bytes_float32,
                d.solve.seconds, 100 * row.relative_cost, 100 * d.engine_cost, d.engine.e_p_im_bar,
                d.engine.e_x_egr);
  return line;
}

nlohmann::json design_json(const expl::BlockingStudyRow& row, const expl::MpcDesign& design,
                           const DesignFigures& d) {
  return {{"design", row.label},
          {"blocks", design.blocking.lengths},
          {"steps", design.constrained_steps},
          {"n", row.n},
          {"m", row.m},
          {"regions", d.regions},
          {"complete", d.solve.complete},
          {"unique_laws", d.tree.unique_laws},
          {"tree_nodes", d.tree.nodes},
          {"tree_truncated", d.tree.truncated},
          {"depth", d.tree.depth},
          {"bytes_float32", d.tree.bytes_float32},
          {"solve_seconds", d.solve.seconds},
          {"tracking_cost", row.tracking_cost},
          {"relative_cost", row.relative_cost},
          {"engine_e_p_im_bar", d.engine.e_p_im_bar},
          {"engine_e_x_egr", d.engine.e_x_egr},
          {"engine_relative_cost", d.engine_cost},
          {"failures", row.failures}};
}

}  // namespace

nlohmann::json run_compile_study(const grids::Grid& grid, const CompileSettings& base,
                                 const StudyArgs& a, std::ostream& text) {
  const int index = a.point >= 0 ? a.point : middle_point(grid);
  if (index >= static_cast<int>(grid.points.size()))
    throw InputError("option --study-point: expected an index below " +
                     std::to_string(grid.points.size()));
  const grids::GridPoint& gp = grid.points[static_cast<std::size_t>(index)];
  const std::vector<expl::MpcDesign> designs = study_designs(base, a.max_blocks);
  expl::CompileOptions o = compile_options(base);
  const expl::PointModel model = expl::point_model(grid, index, 0, o.formulation);
  text << "blocking study at " << model.name << ": fuel step of " << 100 * a.fuel_step
       << " %, LPV model as the plant; cost relative to the unblocked online MPC\n";
  const std::vector<expl::BlockingStudyRow> rows =
      expl::blocking_study(model, designs, fuel_step(gp, model, a.fuel_step), false);

  const std::filesystem::path engine_file = study_engine_file(grid, a.engine);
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
    const DesignFigures d = measure_design(grid, params, model, o.formulation, designs[k],
                                           engine_ref, a.time_limit_s, base.threads);
    const std::string row_line = design_line(rows[k + 1], d);
    md << row_line;
    text << row_line;
    out.push_back(design_json(rows[k + 1], designs[k], d));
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
