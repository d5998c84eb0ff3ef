// `empc limit-cycles`: every feasible grid node held with the explicit FB controller on the
// engine model through small reachable set-point steps; lists the nodes where a command still
// oscillates after settling (tools/sim/limit_cycles.hpp). Exit status 1 if any node does.
#include <cctype>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <ostream>

#include "common/atomic_file.hpp"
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
  bool robustness = false;    // also every engine variant of the study's --robustness
  double perturbation = 0.1;  // of those variants
};

// "A_vgtmax +10%, A_egrmax -10%" -> "A_vgtmax_p10_A_egrmax_m10": a folder name.
std::string case_folder(const std::string& name) {
  std::string f;
  for (char c : name) {
    if (c == '+')
      f += "p";
    else if (c == '-')
      f += "m";
    else if (std::isalnum(static_cast<unsigned char>(c)) || c == '_')
      f += c;
    else if (!f.empty() && f.back() != '_')
      f += '_';
  }
  while (!f.empty() && f.back() == '_') f.pop_back();
  return f;
}

// One engine's check into `dir`, with the summary lines on stdout (prefixed by `label`).
sim::LimitCycleResult check_one(const LimitCycleCliOptions& o, const grids::Grid& grid,
                                const std::vector<std::uint8_t>& blob,
                                const engine::EngineParameters& params,
                                const sim::LimitCycleOptions& lo, const fs::path& dir,
                                const std::string& label, const Output& out) {
  sim::LimitCycleResult r = sim::check_limit_cycles(grid, blob, o.blob, params, lo);
  sim::write_limit_cycles(dir, grid, r, !o.no_plot);
  const auto osc = r.oscillating();
  const sim::NodeCheck* w = r.worst();
  out.text() << "empc limit-cycles" << label << ": " << osc.size() << " of " << r.nodes.size()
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
  out.text() << "  (" << Progress::format_duration(r.seconds) << "; written to " << dir.string()
             << "/limit_cycles.md)\n";
  return r;
}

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
  const std::vector<std::uint8_t> blob = sim::read_blob_file(o.blob);
  const sim::LimitCycleResult r = check_one(o, grid, blob, params, lo, o.out_dir, "", out);
  if (!o.robustness) {
    out.emit(r.to_json());
    if (!r.oscillating().empty()) throw Exit(kExitFailure, "");
    return;
  }
  // The study's engine variants, each into its own folder, and a summary; the noise case is
  // left out: the check holds still and measures swings, which noise is by itself.
  nlohmann::json cases = nlohmann::json::array();
  std::string md =
      "# Limit cycles on the robustness engines\n\n| engine | oscillating nodes | "
      "which | worst node: EGR / VGT amplitude [%] |\n|---|---|---|---|\n";
  std::size_t total = r.oscillating().size();
  auto summarize = [&](const std::string& name, const std::string& folder,
                       const sim::LimitCycleResult& c) {
    std::string which;
    for (const sim::NodeCheck* n : c.oscillating())
      which += (which.empty() ? "" : " ") + std::string("(") + std::to_string(n->i) + "," +
               std::to_string(n->j) + ")";
    const sim::NodeCheck* w = c.worst();
    char worst[96] = "-";
    if (w)
      std::snprintf(worst, sizeof worst, "(%d,%d): %.2f / %.2f", w->i, w->j, w->egr_pct,
                    w->vgt_pct);
    md += "| " + name + " | " + std::to_string(c.oscillating().size()) + " of " +
          std::to_string(c.nodes.size()) + " | " + (which.empty() ? "-" : which) + " | " + worst +
          " |\n";
    cases.push_back({{"engine", name}, {"folder", folder}, {"result", c.to_json()}});
  };
  summarize("nominal", ".", r);
  for (const sim::RobustnessCase& c : sim::robustness_cases(o.perturbation)) {
    if (c.noise) continue;
    const std::string folder = case_folder(c.name);
    const sim::LimitCycleResult v =
        check_one(o, grid, blob, sim::scale_parameters(params, c.scales), lo,
                  fs::path(o.out_dir) / folder, " (" + c.name + ")", out);
    total += v.oscillating().size();
    summarize(c.name, folder, v);
  }
  write_file_atomic(fs::path(o.out_dir) / "robustness.md", md);
  out.text() << "empc limit-cycles: " << total << " oscillating nodes over " << cases.size()
             << " engines (written to " << o.out_dir << "/robustness.md)\n";
  out.emit({{"format", "empc-limit-cycles-robustness"}, {"cases", cases}, {"oscillating", total}});
  if (total > 0) throw Exit(kExitFailure, "");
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
  sub->add_flag("--robustness", o->robustness,
                "Also check every engine variant of the study's --robustness (each folder under "
                "--out; the noise case is left out) and write robustness.md");
  sub->add_option("--perturbation", o->perturbation,
                  "With --robustness: the variants' relative change (0.1 = +-10 %)")
      ->check(CLI::Range(0.0, 0.5));
  sub->add_option("--threads", o->threads, "Worker threads (0: all cores)");
  sub->add_option("-o,--out", o->out_dir, "Output folder (default: limit-cycles)");
  sub->add_flag("--no-plot", o->no_plot, "Skip the PNGs");
  sub->add_flag("--quiet", o->quiet, "No progress lines");
  sub->add_flag("--json", o->json, "Print one JSON object on stdout");
  sub->callback([o] { run_limit_cycles(*o); });
}

}  // namespace empc::cli
