// `empc limit-cycles`: every feasible grid node held with the explicit FB controller on the
// engine model through small reachable set-point steps; lists the nodes where a command still
// oscillates after settling (tools/sim/limit_cycles.hpp). Exit status 1 if any node does.
#include <filesystem>
#include <memory>
#include <ostream>

#include "common/error.hpp"
#include "common/progress.hpp"
#include "grids/grid.hpp"
#include "tools/cli/app.hpp"
#include "tools/engine/engine_parameters.hpp"
#include "tools/sim/limit_cycles.hpp"
#include "tools/sim/loop_controller.hpp"
#include "tools/sim/study.hpp"

namespace empc::cli {

namespace {

namespace fs = std::filesystem;

struct LimitCycleCliOptions {
  std::string grid, blob, engine, nodes, out_dir = "limit-cycles";
  double threshold_pct = 0.5;
  std::vector<double> filter_tau;  // TAU or TAU_P_IM,TAU_X_EGR [s]; empty: the grid config's
  unsigned threads = 0;
  bool json = false, quiet = false, no_plot = false;
};

void run_limit_cycles(const LimitCycleCliOptions& o) {
  const Output out(o.json);
  const grids::Grid grid = grids::load_grid(o.grid);
  const fs::path engine_file =
      o.engine.empty() ? engine::default_engine_parameter_path() : fs::path(o.engine);
  const engine::EngineParameters params = engine::load_engine_parameters(engine_file);
  sim::LimitCycleOptions lo;
  lo.threshold_pct = o.threshold_pct;
  lo.quiet = o.quiet;
  lo.threads = o.threads;
  if (!o.nodes.empty()) lo.nodes = sim::parse_nodes(o.nodes, grid, "--nodes");
  lo.filter = sim::grid_ecu_settings(grid).measurement_filter;
  if (o.filter_tau.size() > 2)
    throw Exit(kExitUsage, "empc limit-cycles: --filter-tau: expected TAU or TAU_P_IM,TAU_X_EGR");
  if (!o.filter_tau.empty()) lo.filter = {o.filter_tau.front(), o.filter_tau.back()};
  sim::LimitCycleResult r =
      sim::check_limit_cycles(grid, sim::read_blob_file(o.blob), o.blob, params, lo);
  sim::write_limit_cycles(o.out_dir, grid, r, !o.no_plot);

  const auto osc = r.oscillating();
  const sim::NodeCheck* w = r.worst();
  out.text() << "empc limit-cycles: " << osc.size() << " of " << r.nodes.size()
             << " checked nodes oscillate (threshold " << o.threshold_pct << " % of travel after "
             << lo.oscillation.still_s << " s; " << r.feasible << " feasible nodes in the grid)\n";
  if (!osc.empty()) {
    out.text() << "  oscillating:";
    for (const sim::NodeCheck* c : osc) out.text() << " (" << c->i << "," << c->j << ")";
    out.text() << "\n";
  }
  if (w)
    out.text() << "  worst node (" << w->i << "," << w->j << ") " << w->n_e_rpm << " rpm "
               << w->fuel_mg << " mg: EGR " << w->egr_pct << " %, VGT " << w->vgt_pct << " %\n";
  out.text() << "  (" << Progress::format_duration(r.seconds) << "; written to " << o.out_dir
             << "/limit_cycles.md)\n";
  out.emit(r.to_json());
  if (!osc.empty()) throw Exit(kExitFailure, "");
}

}  // namespace

void register_limit_cycles(CLI::App& app) {
  auto o = std::make_shared<LimitCycleCliOptions>();
  CLI::App* sub = app.add_subcommand(
      "limit-cycles",
      "Hold every feasible grid node with the explicit FB controller on the engine through small "
      "set-point steps and list the nodes that still oscillate (exit status 1 if any)");
  sub->add_option("--grid", o->grid, "Grid file (from empc grid build)")->required();
  sub->add_option("--blob", o->blob, "Controller blob (from empc compile)")->required();
  sub->add_option("--engine", o->engine, "Engine parameter file (default: the shipped one)");
  sub->add_option("--nodes", o->nodes,
                  "Only these nodes, as speed,fuel indices: 'i,j;i,j' (default: every feasible)");
  sub->add_option("--threshold", o->threshold_pct,
                  "Amplitude above which a node oscillates, percent of the actuator's travel")
      ->check(CLI::Range(0.0, 100.0));
  sub->add_option("--filter-tau", o->filter_tau,
                  "The measurement filter's time constants TAU or TAU_P_IM,TAU_X_EGR in seconds "
                  "(0: none; default: the grid config's ecu.measurement_filter, as the study runs)")
      ->delimiter(',')
      ->check(CLI::Range(0.0, 1.0));
  sub->add_option("--threads", o->threads, "Worker threads (0: all cores)");
  sub->add_option("-o,--out", o->out_dir, "Output folder (default: limit-cycles)");
  sub->add_flag("--no-plot", o->no_plot, "Skip the PNGs");
  sub->add_flag("--quiet", o->quiet, "No progress lines");
  sub->add_flag("--json", o->json, "Print one JSON object on stdout");
  sub->callback([o] { run_limit_cycles(*o); });
}

}  // namespace empc::cli
