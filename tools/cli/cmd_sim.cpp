// `empc simulate` and `empc study`: the engine model in closed loop with the controllers
// (tools/sim), one run with its CSV and plot, or the paper's comparison of the three schemes.
#include <algorithm>
#include <filesystem>
#include <memory>
#include <ostream>

#include "common/atomic_file.hpp"
#include "common/error.hpp"
#include "common/json_read.hpp"
#include "common/progress.hpp"
#include "grids/grid.hpp"
#include "grids/weights_file.hpp"
#include "tools/cli/app.hpp"
#include "tools/cli/compile_options.hpp"
#include "tools/engine/engine_plant.hpp"
#include "tools/sim/closed_loop.hpp"
#include "tools/sim/metrics.hpp"
#include "tools/sim/sim_plots.hpp"
#include "tools/sim/study.hpp"
#include "tools/sim/training.hpp"
#include "tools/sim/tuning.hpp"
#include "tools/sim/verdict.hpp"

namespace empc::cli {

namespace {

namespace fs = std::filesystem;

// The ECU functions in the loop (grids::EcuSettings), as the config has them unless these say
// otherwise.
struct EcuCliOptions {
  std::string smoke_limiter = "config";  // config (the grid config's ecu.smoke_limiter), on, off
  double smoke_limiter_lambda = 0;       // 0: the config's
  std::vector<double> filter_tau;        // TAU or TAU_P_IM,TAU_X_EGR [s]; empty: the config's
};

// The ECU settings of a run: the grid config's `ecu` section with the options' overrides.
grids::EcuSettings resolve_ecu(const EcuCliOptions& o, const grids::Grid& grid,
                               const std::string& command) {
  grids::EcuSettings e = sim::grid_ecu_settings(grid);
  if (o.smoke_limiter != "config") e.smoke_limiter.enabled = o.smoke_limiter == "on";
  if (o.smoke_limiter_lambda > 0) {
    const double floor = sim::grid_limits(grid).lambda_min;
    if (o.smoke_limiter_lambda < floor)
      throw Exit(kExitUsage, command +
                                 ": --smoke-limiter-lambda: expected a value at or above "
                                 "the smoke limit lambda_min = " +
                                 std::to_string(floor));
    e.smoke_limiter.lambda_min = o.smoke_limiter_lambda;
  }
  if (!o.filter_tau.empty()) {
    if (o.filter_tau.size() > 2)
      throw Exit(kExitUsage, command + ": --filter-tau: expected TAU or TAU_P_IM,TAU_X_EGR");
    e.measurement_filter.tau_p_im_s = o.filter_tau.front();
    e.measurement_filter.tau_x_egr_s = o.filter_tau.back();
  }
  return e;
}

void add_ecu_options(CLI::App* sub, EcuCliOptions& opts) {
  EcuCliOptions* o = &opts;
  sub->add_option("--smoke-limiter", o->smoke_limiter,
                  "The fuel limited to what gives lambda_O = the limiter's lambda at the current "
                  "air charge, as an ECU's smoke limiter does: config (the grid config's "
                  "ecu.smoke_limiter), on or off")
      ->check(CLI::IsMember({"config", "on", "off"}));
  sub->add_option(
         "--smoke-limiter-lambda", o->smoke_limiter_lambda,
         "The smoke limiter's lambda_O (default: the config's ecu.smoke_limiter.lambda_min)")
      ->check(CLI::Range(1.0, 5.0));
  sub->add_option("--filter-tau", o->filter_tau,
                  "The measurement filter's time constants TAU or TAU_P_IM,TAU_X_EGR in seconds "
                  "(first-order low-pass on the measured p_im and x_egr; 0: none; default: the "
                  "config's ecu.measurement_filter)")
      ->delimiter(',')
      ->check(CLI::Range(0.0, 1.0));
}

struct SimOptions {
  std::string scheme = "fb", impl = "online", scenario = "steps";
  std::string grid, blob, engine, cycle, out_dir, weights;
  double noise_p_im = 0, noise_x_egr = 0;
  unsigned long seed = 1;
  bool json = false, quiet = false, no_plot = false;
  EcuCliOptions ecu;
};

void run_simulate(const SimOptions& o) {
  const Output out(o.json);
  const sim::Scheme scheme = sim::parse_scheme(o.scheme, "--scheme");
  const sim::Impl impl = sim::parse_impl(o.impl, "--impl");
  const grids::Grid grid = o.weights.empty()
                               ? grids::load_grid(o.grid)
                               : grids::with_weights(grids::load_grid(o.grid), o.weights);
  const fs::path engine_file =
      o.engine.empty() ? engine::default_engine_parameter_path() : fs::path(o.engine);
  const engine::EngineParameters params = engine::load_engine_parameters(engine_file);
  const sim::Scenario scenario = sim::make_scenario(
      o.scenario, params, o.cycle, grid.dt_s, "--scenario", sim::ScenarioContext{&grid, o.seed});

  std::unique_ptr<sim::OnlineGrid> online;
  std::unique_ptr<sim::LoopController> ctrl;
  if (impl == sim::Impl::Explicit) {
    if (o.blob.empty())
      throw Exit(kExitUsage,
                 "empc simulate: --impl explicit needs --blob FILE (from empc compile)");
    ctrl = sim::make_explicit_controller(sim::read_blob_file(o.blob), o.blob);
  } else {
    // with a blob, the online QPs are the ones it was compiled from
    online = std::make_unique<sim::OnlineGrid>(sim::build_online_grid(
        grid, o.blob.empty() ? expl::FormulationOptions{} : blob_formulation(o.blob)));
    ctrl = sim::make_online_controller(*online, impl);
  }
  engine::EnginePlant plant(params);
  Progress progress("simulate " + o.scenario + " " + o.scheme + " (" + o.impl + ")",
                    static_cast<long>(scenario.duration_s()), "s simulated", o.quiet);
  sim::LoopOptions lo;
  lo.progress = &progress;
  lo.noise_sd = Eigen::Vector2d(o.noise_p_im, o.noise_x_egr);
  sim::set_ecu(lo, resolve_ecu(o.ecu, grid, "empc simulate"));
  lo.torque_per_mg = engine::indicated_torque_per_mg(params);
  sim::Trace trace = sim::run_closed_loop(grid, plant, *ctrl, scheme, scenario, lo);
  trace.impl = sim::impl_name(impl);
  progress.finish();

  const std::string stem = o.scenario + "_" + o.scheme + "_" + o.impl;
  const fs::path csv = fs::path(o.out_dir) / (stem + ".csv"),
                 png = fs::path(o.out_dir) / (stem + ".png");
  write_file_atomic(csv, sim::trace_csv(trace));
  if (!o.no_plot) sim::plot_trace(png, trace, scenario.plot_seconds);
  const sim::RunMetrics m =
      sim::run_metrics(trace, sim::grid_limits(grid), scenario.dt_s, grid.points.front().u_max[1]);
  out.text() << "empc simulate: " << o.scenario << ", " << sim::scheme_title(scheme) << " ("
             << o.impl << "), " << trace.rows.size() << " steps of " << scenario.dt_s * 1000
             << " ms\n"
             << "  mean |e_p_im| " << m.e_p_im_bar << " bar, mean |e_x_egr| " << m.e_x_egr
             << "\n  smoke (lambda < min) " << m.smoke_s << " s, p_im over " << m.p_im_over_s
             << " s, p_em over " << m.p_em_over_s << " s, largest VGT excursion "
             << m.vgt_excursion_pct << " %, travel EGR " << m.travel_egr_pct << " %, VGT "
             << m.travel_vgt_pct << " %\n"
             << "  theta clamped at " << m.theta_clamped << " steps, QP failures at " << m.qp_failed
             << " steps\n  wrote " << csv.string() << (o.no_plot ? "" : " and " + png.string())
             << "\n";
  nlohmann::json j = sim::metrics_json(m);
  j["scenario"] = o.scenario;
  j["scheme"] = o.scheme;
  j["impl"] = o.impl;
  j["steps"] = trace.rows.size();
  j["csv"] = csv.string();
  j["png"] = o.no_plot ? nlohmann::json() : nlohmann::json(png.string());
  out.emit(j);
}

// The tuning's default training set as --train takes it (one list: tools/sim/training.cpp).
std::string default_training_list() {
  std::string list;
  for (const std::string& n : sim::default_training_names()) list += (list.empty() ? "" : ",") + n;
  return list;
}

struct StudyCliOptions {
  sim::StudyOptions study;
  std::string impl = "explicit";
  bool json = false, no_plot = false;
  bool tune = false;
  std::string train = default_training_list(), phases = "fb,ff";
  int tune_evals = 40, tune_region_evals = 12;
  double tune_range = 3;
  int tune_variants = sim::TuningOptions{}.engine_variants;
  double tune_spread = sim::TuningOptions{}.variant_spread;
  std::string write_config, config, write_grid, write_weights;
  std::vector<int> blocks;  // the online design's move blocks when there is no blob
  // The EGR smoke guard: "config" (the grid config's setpoint.egr_smoke_guard), "on" or "off",
  // with the config's band and rate unless these are given.
  std::string egr_guard = "config";
  std::vector<double> egr_guard_lambda;  // lambda_full, lambda_zero
  double egr_guard_recover = 0;          // per second; 0: the config's
  EcuCliOptions ecu;
};

// The study's EGR smoke guard from the grid's config and the options that override it.
grids::EgrSmokeGuardSettings resolve_egr_guard(const StudyCliOptions& o) {
  grids::EgrSmokeGuardSettings g =
      sim::grid_setpoint_settings(grids::load_grid(o.study.grid)).egr_smoke_guard;
  if (o.egr_guard != "config") g.enabled = o.egr_guard == "on";
  if (!o.egr_guard_lambda.empty()) {
    if (o.egr_guard_lambda.size() != 2 || !(o.egr_guard_lambda[0] > o.egr_guard_lambda[1]))
      throw Exit(kExitUsage, "empc study: --egr-guard-lambda: expected FULL,ZERO with FULL > ZERO");
    g.lambda_full = o.egr_guard_lambda[0];
    g.lambda_zero = o.egr_guard_lambda[1];
  }
  if (o.egr_guard_recover > 0) g.recover_per_s = o.egr_guard_recover;
  return g;
}

// The online controllers' formulation: the blob's design, else --blocks, else the shipped one.
expl::FormulationOptions online_formulation(const StudyCliOptions& o) {
  if (!o.study.blob.empty()) return blob_formulation(o.study.blob.string());
  if (o.blocks.empty()) return {};
  CompileSettings s;
  s.blocks = o.blocks;
  return compile_options(s).formulation;
}

std::vector<std::string> split_list(const std::string& s) {
  std::vector<std::string> v;
  std::size_t a = 0;
  while (a <= s.size()) {
    const std::size_t b = std::min(s.find(',', a), s.size());
    if (b > a) v.push_back(s.substr(a, b - a));
    a = b + 1;
  }
  return v;
}

// --tune: the FB and FF weights of every visited region, on the training set
// (tools/sim/tuning.hpp).
void run_tuning_cli(const StudyCliOptions& o) {
  const Output out(o.json);
  const grids::Grid grid =
      o.study.weights.empty()
          ? grids::load_grid(o.study.grid)
          : grids::with_weights(grids::load_grid(o.study.grid), o.study.weights);
  const fs::path engine_file =
      o.study.engine.empty() ? engine::default_engine_parameter_path() : o.study.engine;
  sim::TuningOptions t;
  t.training = split_list(o.train);
  t.seed = o.study.seed;
  t.phases = sim::parse_phases(o.phases, "--tune-phases");
  t.impl = sim::parse_impl(o.impl == "explicit" ? "online" : o.impl, "--impl");
  t.formulation = online_formulation(o);
  t.shared_evals = o.tune_evals;
  t.region_evals = o.tune_region_evals;
  t.log10_range = o.tune_range;
  t.engine_variants = o.tune_variants;
  t.variant_spread = o.tune_spread;
  t.threads = o.study.threads;
  t.quiet = o.study.quiet;
  const sim::TuningResult r =
      sim::tune_weights(grid, engine::load_engine_parameters(engine_file), t);
  const fs::path dir = o.study.out_dir;
  const std::string stem = std::string("tuning_") + sim::impl_name(t.impl);
  write_file_atomic(dir / (stem + ".md"), r.markdown());
  nlohmann::json j = r.to_json();
  write_file_atomic(dir / (stem + ".json"), j.dump(2) + "\n");
  if (!o.write_config.empty()) {
    const fs::path in = o.config.empty()
                            ? fs::path(EMPC_SOURCE_DIR) / "data" / "config" / "grid.json"
                            : fs::path(o.config);
    sim::write_tuned_config(in, r, o.write_config);
    j["config_written"] = o.write_config;
  }
  if (!o.write_grid.empty()) {
    grids::save_grid(r.tuned, o.write_grid);
    j["grid_written"] = o.write_grid;
  }
  if (!o.write_weights.empty()) {
    grids::save_weights(r.tuned.regions,
                        {{"tuned_by", "empc study --tune"},
                         {"impl", r.impl},
                         {"training", o.train},
                         {"seed", o.study.seed},
                         {"phases", o.phases},
                         {"shared_evals", o.tune_evals},
                         {"region_evals", o.tune_region_evals},
                         {"engine_variants", o.tune_variants},
                         {"variant_spread", o.tune_spread},
                         {"grid", o.study.grid.string()}},
                        o.write_weights);
    j["weights_written"] = o.write_weights;
  }
  out.text() << r.markdown() << "(written to " << dir.string() << ")\n";
  out.emit(j);
}

void run_study_cli(StudyCliOptions o) {
  const Output out(o.json);
  if (o.tune) {
    run_tuning_cli(o);
    return;
  }
  o.study.impl = sim::parse_impl(o.impl, "--impl");
  o.study.plots = !o.no_plot;
  if (!o.study.cycle.empty() && o.study.scenario != "whtc")
    throw Exit(kExitUsage,
               "empc study: --cycle replaces the WHTC's table: it needs --scenario whtc, got '" +
                   o.study.scenario + "'");
  if (!o.tune && (o.study.impl == sim::Impl::Explicit || o.study.compare) && o.study.blob.empty())
    throw Exit(kExitUsage,
               "empc study: the explicit controllers (--impl explicit or --compare) "
               "need --blob FILE (from empc compile)");
  o.study.formulation = online_formulation(o);
  o.study.egr_guard = resolve_egr_guard(o);
  const grids::EcuSettings ecu = resolve_ecu(o.ecu, grids::load_grid(o.study.grid), "empc study");
  o.study.smoke_limiter = ecu.smoke_limiter;
  o.study.filter = ecu.measurement_filter;
  const sim::StudyResult r = sim::run_study(o.study);
  out.text() << r.markdown() << "\n(" << Progress::format_duration(r.seconds) << "; written to "
             << o.study.out_dir.string() << ")\n";
  out.emit(r.to_json());
}

struct VerdictCliOptions {
  std::vector<std::string> candidates;  // LABEL=FILE
  std::string reference, out;
  bool json = false, strict = false;
};

sim::VerdictInput verdict_input(const std::string& label, const std::string& file) {
  return {label, JsonReader::from_file(file).doc(), file};
}

void run_verdict(const VerdictCliOptions& o) {
  const Output out(o.json);
  std::vector<sim::VerdictInput> c;
  for (const std::string& s : o.candidates) {
    const std::size_t eq = s.find('=');
    if (eq == std::string::npos || eq == 0 || eq + 1 == s.size())
      throw Exit(kExitUsage, "empc verdict: --candidate: expected LABEL=FILE, got '" + s + "'");
    c.push_back(verdict_input(s.substr(0, eq), s.substr(eq + 1)));
  }
  const sim::Verdict v =
      sim::make_verdict(c, verdict_input("online unblocked (reference)", o.reference));
  const std::string md = "# Control-quality verdict\n\n" + v.table;
  if (!o.out.empty()) write_file_atomic(o.out, md);
  out.text() << md;
  out.emit(v.to_json());
  if (o.strict && !v.all_met()) throw Exit(kExitFailure, "empc verdict: goals not met");
}

// The study's EGR smoke guard options (StudyCliOptions::egr_guard and its overrides).
void add_egr_guard_options(CLI::App* sub, StudyCliOptions& opts) {
  StudyCliOptions* o = &opts;
  sub->add_option("--egr-guard", o->egr_guard,
                  "The x_egr set-point's smoke guard (r_x_egr lowered as lambda_O nears the smoke "
                  "limit): config (the grid config's setpoint.egr_smoke_guard), on or off")
      ->check(CLI::IsMember({"config", "on", "off"}));
  sub->add_option("--egr-guard-lambda", o->egr_guard_lambda,
                  "The guard's band FULL,ZERO: r_x_egr is the map's at lambda_O >= FULL, 0 at "
                  "<= ZERO (default: the config's)")
      ->delimiter(',');
  sub->add_option("--egr-guard-recover", o->egr_guard_recover,
                  "The guard's largest rise of the set-point's scale per second (default: the "
                  "config's)")
      ->check(CLI::Range(0.0, 1000.0));
}

}  // namespace

void register_verdict(CLI::App& app) {
  auto o = std::make_shared<VerdictCliOptions>();
  CLI::App* sub = app.add_subcommand(
      "verdict",
      "The control-quality goals: explicit studies against the unblocked online MPC's study");
  sub->add_option("--candidate", o->candidates,
                  "LABEL=FILE: a study JSON (empc study ... -o DIR writes DIR/study_whtc.json)")
      ->required();
  sub->add_option("--reference", o->reference,
                  "The unblocked online MPC's study JSON (same scenario, weights tuned by the "
                  "same method)")
      ->required();
  sub->add_option("-o,--out", o->out, "Write the Markdown table to this file");
  sub->add_flag("--strict", o->strict, "Exit 1 unless every goal is met");
  sub->add_flag("--json", o->json, "Print one JSON object on stdout");
  sub->callback([o] { run_verdict(*o); });
}

void register_simulate(CLI::App& app) {
  auto o = std::make_shared<SimOptions>();
  CLI::App* sub = app.add_subcommand(
      "simulate", "Closed-loop simulation of a control scheme on the engine model (CSV and PNG)");
  sub->add_option("--scheme", o->scheme,
                  "fb (FB MPC only), lut-ff (LUT FF + FB), mpc-ff (FF MPC + FB)")
      ->check(CLI::IsMember({"fb", "lut-ff", "mpc-ff"}));
  sub->add_option("--impl", o->impl,
                  "explicit (the C runtime on --blob), online (the QPs each step, same design), "
                  "online-unblocked (the paper's N = 50 free moves)")
      ->check(CLI::IsMember({"explicit", "online", "online-unblocked"}));
  sub->add_option("--scenario", o->scenario,
                  "steps, mismatch, whtc, idle, random (seeded, --seed) or setpoints")
      ->check(CLI::IsMember(sim::scenario_names()));
  sub->add_option("--grid", o->grid, "Grid file (from empc grid build)")->required();
  sub->add_option("--blob", o->blob,
                  "Controller blob (from empc compile), for --impl explicit; with --impl online "
                  "its manifest gives the design");
  sub->add_option("--engine", o->engine, "Engine parameter file (default: the shipped one)");
  sub->add_option("--cycle", o->cycle, "Normalised WHTC CSV (default: the shipped one)");
  sub->add_option("-o,--out", o->out_dir, "Output folder")->required();
  sub->add_option("--seed", o->seed, "Seed of the random scenario");
  add_ecu_options(sub, o->ecu);
  sub->add_option("--weights", o->weights,
                  "Weights file (empc study --tune --write-weights) for the online controllers");
  sub->add_option("--noise-p-im", o->noise_p_im,
                  "Measurement noise on p_im, standard deviation [bar]")
      ->check(CLI::Range(0.0, 1.0));
  sub->add_option("--noise-x-egr", o->noise_x_egr, "Measurement noise on x_egr, standard deviation")
      ->check(CLI::Range(0.0, 0.5));
  sub->add_flag("--no-plot", o->no_plot, "Skip the PNG");
  sub->add_flag("--quiet", o->quiet, "No progress lines");
  sub->add_flag("--json", o->json, "Print one JSON object on stdout");
  sub->callback([o] { run_simulate(*o); });
}

void register_study(CLI::App& app) {
  auto o = std::make_shared<StudyCliOptions>();
  CLI::App* sub = app.add_subcommand(
      "study", "The paper's comparison of the three schemes on a scenario (Table 1 form, plots)");
  sub->add_option("--scenario", o->study.scenario,
                  "steps, mismatch, whtc, idle, random (seeded, --seed) or setpoints")
      ->check(CLI::IsMember(sim::scenario_names()));
  sub->add_option("--grid", o->study.grid, "Grid file (from empc grid build)")->required();
  sub->add_option("--blob", o->study.blob,
                  "Controller blob (from empc compile); the online controllers take its design "
                  "from its manifest");
  sub->add_option("--impl", o->impl, "explicit, online or online-unblocked")
      ->check(CLI::IsMember({"explicit", "online", "online-unblocked"}));
  sub->add_option("--engine", o->study.engine, "Engine parameter file (default: the shipped one)");
  sub->add_option("--cycle", o->study.cycle,
                  "A normalised cycle CSV in the WHTC's form (time_s, speed_norm_percent, "
                  "torque_norm_percent, motoring) run as --scenario whtc (default: the shipped "
                  "WHTC)");
  sub->add_option("-o,--out", o->study.out_dir, "Output folder")->required();
  sub->add_flag("--compare", o->study.compare,
                "Also run the other implementation (explicit <-> online) and report the largest "
                "trajectory difference per scheme");
  sub->add_flag("--robustness", o->study.robustness,
                "Also run perturbed engines (A_vgtmax, A_egrmax, eta_tmmax) and measurement noise");
  sub->add_option("--perturbation", o->study.perturbation, "Relative perturbation (0.1 = +-10 %)")
      ->check(CLI::Range(0.0, 0.9));
  sub->add_option("--threads", o->study.threads, "Worker threads (0: all cores)");
  sub->add_option("--seed", o->study.seed, "Seed of the random scenario");
  sub->add_option("--blocks", o->blocks,
                  "Without --blob: the online controllers' move blocks, e.g. 1,2 (default: the "
                  "shipped design)")
      ->delimiter(',');
  sub->add_flag("--smoke-floor", o->study.smoke_floor,
                "Also run the scenario with no controller (EGR shut, VGT fixed): the time below "
                "the smoke limit that turbo lag leaves to any air-path controller");
  add_ecu_options(sub, o->ecu);
  add_egr_guard_options(sub, *o);
  sub->add_option("--weights", o->study.weights,
                  "Weights file (from --tune --write-weights) for the online controllers, and "
                  "the start of --tune; default: the grid's");
  sub->add_option("--write-weights", o->write_weights,
                  "With --tune: write the tuned weights to this weights file");
  sub->add_flag("--tune", o->tune,
                "Instead of the study: tune the FB (Q_e, R) and FF (Q_ff, R_ff) weights of every "
                "region the training set visits, with the engine in the loop (online controllers "
                "of --impl, default online with the design of --blob or the shipped one; NLopt "
                "Subplex; docs/tuning.md)");
  sub->add_option("--train", o->train,
                  "With --tune: the training scenarios, comma-separated (never whtc)");
  sub->add_option("--tune-phases", o->phases, "With --tune: fb, ff or fb,ff")
      ->check(CLI::IsMember({"fb", "ff", "fb,ff"}));
  sub->add_option("--tune-evals", o->tune_evals,
                  "With --tune: training-set runs of the shared stage, per phase")
      ->check(CLI::Range(1, 10000));
  sub->add_option("--tune-region-evals", o->tune_region_evals,
                  "With --tune: training-set runs per visited region and phase (0: shared only)")
      ->check(CLI::Range(0, 10000));
  sub->add_option("--tune-range", o->tune_range,
                  "With --tune: each weight multiplier within 10^(+-range) of the start")
      ->check(CLI::Range(0.1, 6.0));
  sub->add_option("--tune-variants", o->tune_variants,
                  "With --tune: engine variants drawn (with --seed) for the training set besides "
                  "the nominal engine, each of A_vgtmax, A_egrmax, eta_tmmax scaled within "
                  "1 +- --tune-spread (0: nominal only)")
      ->check(CLI::Range(0, 8));
  sub->add_option("--tune-spread", o->tune_spread,
                  "With --tune: the engine variants' largest relative change of each parameter")
      ->check(CLI::Range(0.0, 0.3));
  sub->add_option("--write-config", o->write_config,
                  "With --tune: write the grid config with the tuned weights to this file");
  sub->add_option("--write-grid", o->write_grid,
                  "With --tune: write the grid with the tuned weights to this file (for a study "
                  "or a compile with them)");
  sub->add_option("--config", o->config,
                  "With --write-config: the config to start from (default: the shipped one)");
  sub->add_flag("--no-plot", o->no_plot, "Skip the PNGs");
  sub->add_flag("--quiet", o->study.quiet, "No progress lines");
  sub->add_flag("--json", o->json, "Print one JSON object on stdout");
  sub->callback([o] { run_study_cli(*o); });
}

}  // namespace empc::cli
