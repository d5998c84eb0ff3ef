#include "tools/sim/study.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <sstream>

#include "common/atomic_file.hpp"
#include "common/error.hpp"
#include "common/parallel.hpp"
#include "common/progress.hpp"
#include "grids/grid_config.hpp"
#include "grids/weights_file.hpp"
#include "tools/engine/engine_plant.hpp"
#include "tools/sim/oscillation.hpp"
#include "tools/sim/sim_plots.hpp"

namespace empc::sim {

namespace fs = std::filesystem;

namespace {

constexpr Scheme kSchemes[] = {Scheme::Fb, Scheme::LutFf, Scheme::MpcFf};

double change_pct(double v, double ref) {
  return ref > 0 ? 100.0 * (v - ref) / ref : NAN;
}

// One closed-loop run of the study.
struct Job {
  std::size_t case_index;  // into the cases (0 = nominal)
  Scheme scheme;
  Impl impl;
  bool at_node = false;   // the compare's run held at one grid node
  bool shadowed = false;  // the other implementation shadows this run (same inputs)
  Trace trace;
  RunMetrics metrics;
};

// The compare's node: the feasible grid node nearest (in grid steps) to the scenario's median
// operating point, so the held runs are where the scenario spends its time.
const grids::GridPoint& compare_node(const grids::Grid& grid, const Scenario& sc) {
  std::vector<double> n = sc.n_e_rpm, w = sc.fuel_mg;
  std::nth_element(n.begin(), n.begin() + n.size() / 2, n.end());
  std::nth_element(w.begin(), w.begin() + w.size() / 2, w.end());
  const double n_med = n[n.size() / 2], w_med = w[w.size() / 2];
  const double dn = grid.n_e_rpm[1] - grid.n_e_rpm[0], dw = grid.fuel_mg[1] - grid.fuel_mg[0];
  const grids::GridPoint* best = nullptr;
  double best_d = INFINITY;
  for (const grids::GridPoint& p : grid.points) {
    const double d = std::hypot((p.n_e_rpm - n_med) / dn, (p.fuel_mg - w_med) / dw);
    if (p.feasible && d < best_d) best = &p, best_d = d;
  }
  if (!best) throw InputError("study: the grid has no feasible point");
  return *best;
}

}  // namespace

std::vector<RobustnessCase> robustness_cases(double f) {
  char up[32], down[32];
  std::snprintf(up, sizeof up, " +%.0f%%", 100 * f);
  std::snprintf(down, sizeof down, " -%.0f%%", 100 * f);
  std::vector<RobustnessCase> cases;
  for (const char* p : kPerturbedParameters) {
    cases.push_back({p + std::string(up), {{p, 1 + f}}, false});
    cases.push_back({p + std::string(down), {{p, 1 - f}}, false});
  }
  cases.push_back({"all" + std::string(up),
                   {{"A_vgtmax", 1 + f}, {"A_egrmax", 1 + f}, {"eta_tmmax", 1 + f}},
                   false});
  cases.push_back({"all" + std::string(down),
                   {{"A_vgtmax", 1 - f}, {"A_egrmax", 1 - f}, {"eta_tmmax", 1 - f}},
                   false});
  // the VGT's and the EGR valve's effective areas against each other: the worst mix for the
  // feedforward, which assumes both
  cases.push_back({"A_vgtmax" + std::string(up) + ", A_egrmax" + down,
                   {{"A_vgtmax", 1 + f}, {"A_egrmax", 1 - f}},
                   false});
  cases.push_back({"measurement noise", {}, true});
  return cases;
}

std::vector<SchemeRow> scheme_rows(const std::vector<RunMetrics>& metrics) {
  std::vector<SchemeRow> rows;
  for (std::size_t i = 0; i < metrics.size() && i < 3; ++i) {
    SchemeRow r;
    r.scheme = scheme_name(kSchemes[i]);
    r.title = scheme_title(kSchemes[i]);
    r.m = metrics[i];
    r.d_e_p_im_pct = change_pct(r.m.e_p_im_bar, metrics[0].e_p_im_bar);
    r.d_e_x_egr_pct = change_pct(r.m.e_x_egr, metrics[0].e_x_egr);
    rows.push_back(r);
  }
  return rows;
}

namespace {

// The config a grid was built with, as recorded in its provenance when it can be read, else the
// shipped config (data/config/grid.json); empty when neither loads.
std::optional<grids::GridConfig> grid_config_of(const grids::Grid& grid) {
  std::vector<fs::path> candidates;
  if (grid.provenance.is_object() && grid.provenance.contains("config") &&
      grid.provenance["config"].is_string())
    candidates.emplace_back(grid.provenance["config"].get<std::string>());
  candidates.push_back(fs::path(EMPC_SOURCE_DIR) / "data" / "config" / "grid.json");
  for (const fs::path& p : candidates) {
    std::error_code ec;
    if (p.empty() || !fs::is_regular_file(p, ec)) continue;
    try {
      return grids::load_grid_config(p);
    } catch (const InputError&) {
      continue;  // a config that moved or changed: try the next
    }
  }
  return std::nullopt;
}

}  // namespace

EngineLimits grid_limits(const grids::Grid& grid) {
  EngineLimits lim;
  if (const std::optional<grids::GridConfig> c = grid_config_of(grid)) {
    lim.lambda_min = c->limits.lambda_min;
    lim.p_im_max_bar = c->limits.p_im_max_bar;
    lim.p_em_max_bar = c->calibration.p_em_max_bar;
  }
  return lim;
}

grids::SetpointSettings grid_setpoint_settings(const grids::Grid& grid) {
  const std::optional<grids::GridConfig> c = grid_config_of(grid);
  return c ? c->setpoint : grids::SetpointSettings{};
}

grids::EcuSettings grid_ecu_settings(const grids::Grid& grid) {
  const std::optional<grids::GridConfig> c = grid_config_of(grid);
  return c ? c->ecu : grids::EcuSettings{};
}

namespace {

// What every run of the study shares: the grid, the engines of the cases, the scenario and the
// controllers' sources.
struct StudySetup {
  grids::Grid grid;
  engine::EngineParameters nominal;
  Scenario scenario;
  EngineLimits limits;
  grids::EgrSmokeGuardSettings egr_guard;
  grids::EcuSettings ecu;
  std::vector<std::uint8_t> blob;      // the explicit controllers (explicit impl or compare)
  std::unique_ptr<OnlineGrid> online;  // the online controllers (online impl or compare)
  Impl other = Impl::Online;           // the implementation the compare runs besides o.impl
  std::vector<RobustnessCase> cases;   // nominal, then the robustness cases
  std::vector<engine::EngineParameters> params;  // per case
  const grids::GridPoint* node = nullptr;        // of the compare's held runs
  Scenario held;                                 // the compare's held runs at the node
};

void setup_study(const StudyOptions& o, StudySetup& s) {
  s.grid = o.weights.empty() ? grids::load_grid(o.grid)
                             : grids::with_weights(grids::load_grid(o.grid), o.weights);
  fs::path engine_file = o.engine;
  if (engine_file.empty()) engine_file = engine::default_engine_parameter_path();
  s.nominal = engine::load_engine_parameters(engine_file);
  s.scenario = make_scenario(o.scenario, s.nominal, o.cycle, s.grid.dt_s, "--scenario",
                             ScenarioContext{&s.grid, o.seed});
  s.limits = o.limits ? *o.limits : grid_limits(s.grid);
  s.egr_guard = o.egr_guard ? *o.egr_guard : grid_setpoint_settings(s.grid).egr_smoke_guard;
  s.ecu = grid_ecu_settings(s.grid);
  if (o.smoke_limiter) s.ecu.smoke_limiter = *o.smoke_limiter;
  if (o.filter) s.ecu.measurement_filter = *o.filter;

  if (o.impl == Impl::Explicit || o.compare) {
    if (o.blob.empty())
      throw InputError("study: the explicit controllers need a blob (--blob, from empc compile)");
    s.blob = read_blob_file(o.blob.string());
  }
  if (o.impl != Impl::Explicit || o.compare)
    s.online = std::make_unique<OnlineGrid>(build_online_grid(s.grid, o.formulation));
  s.other = o.impl == Impl::Explicit ? Impl::Online : Impl::Explicit;

  s.cases = {{"nominal", {}, false}};
  if (o.robustness)
    for (RobustnessCase& c : robustness_cases(o.perturbation)) s.cases.push_back(c);
  for (const RobustnessCase& c : s.cases) s.params.push_back(scale_parameters(s.nominal, c.scales));

  // The compare's held runs: 20 s at one node with set-point steps the engine can follow. (Steps
  // it cannot follow, e.g. p_im down 0.05 bar at low load with the VGT already at its limit,
  // saturate both actuators; the saturated loop oscillates and grows a 1e-12 difference of the
  // laws into 4e-3 within 20 s.)
  // Only with compare (and a scenario to take the median of).
  s.node = o.compare && s.scenario.size() > 0 ? &compare_node(s.grid, s.scenario) : nullptr;
  if (s.node)
    s.held = node_scenario(s.node->n_e_rpm, s.node->fuel_mg, 20,
                           {{0.02, 0.0}, {0.02, 0.01}, {-0.02, -0.01}}, s.grid.dt_s);
}

// Every scheme on every case with o.impl (the nominal ones shadowed by the other implementation
// with compare); with compare also the other implementation's nominal runs and both held at the
// node.
std::vector<Job> plan_jobs(const StudyOptions& o, const StudySetup& s) {
  std::vector<Job> jobs;
  for (std::size_t c = 0; c < s.cases.size(); ++c)
    for (Scheme k : kSchemes) jobs.push_back({c, k, o.impl, false, c == 0 && o.compare, {}, {}});
  if (o.compare)
    for (Scheme k : kSchemes) {
      jobs.push_back({0, k, s.other, false, false, {}, {}});
      for (Impl i : {o.impl, s.other}) jobs.push_back({0, k, i, true, false, {}, {}});
    }
  return jobs;
}

// The closed loops of the jobs, in parallel: each job's trace (kept for the nominal case) and
// metrics.
void run_jobs(const StudyOptions& o, const StudySetup& s, std::vector<Job>& jobs) {
  const auto controller = [&](Impl impl) {
    return impl == Impl::Explicit ? make_explicit_controller(s.blob, o.blob.string())
                                  : make_online_controller(*s.online, impl);
  };
  Progress progress("study " + o.scenario,
                    static_cast<long>(jobs.size()) * static_cast<long>(s.scenario.duration_s()),
                    "s simulated", o.quiet);
  parallel_for(
      jobs.size(),
      [&](std::size_t i) {
        Job& j = jobs[i];
        engine::EnginePlant plant(s.params[j.case_index]);
        std::unique_ptr<LoopController> ctrl = controller(j.impl), shadow;
        LoopOptions lo;
        if (!j.at_node) lo.progress = &progress;
        // The held runs compare two implementations' laws: nothing between engine and controller.
        if (!j.at_node) {
          lo.egr_guard = s.egr_guard;
          set_ecu(lo, s.ecu);
          lo.torque_per_mg = engine::indicated_torque_per_mg(s.params[j.case_index]);
        }
        if (j.shadowed) {
          shadow = controller(s.other);
          lo.shadow = shadow.get();
        }
        if (s.cases[j.case_index].noise) {
          lo.noise_sd = o.noise_sd;
          lo.noise_seed = 1000 + static_cast<unsigned long>(j.scheme);
        }
        j.trace =
            run_closed_loop(s.grid, plant, *ctrl, j.scheme, j.at_node ? s.held : s.scenario, lo);
        j.trace.impl = impl_name(j.impl);
        j.metrics =
            run_metrics(j.trace, s.limits, s.scenario.dt_s,
                        s.online ? s.online->skeleton.u_max[1] : 100.0, actuator_range(s.grid));
        if (j.case_index > 0) j.trace.rows = {};  // only the metrics of robustness runs are kept
      },
      o.threads);
  progress.finish();
}

// The study's figures from the finished jobs: the scheme rows of each case, the paper's
// ordering, and explicit against online per scheme.
StudyResult collect_result(const StudyOptions& o, const StudySetup& s,
                           const std::vector<Job>& jobs) {
  StudyResult r;
  r.scenario = o.scenario;
  r.impl = impl_name(o.impl);
  r.ecu = s.ecu;
  r.egr_guard = s.egr_guard;
  if (o.smoke_floor) r.smoke_floor = smoke_floor(s.grid, s.nominal, s.scenario, s.limits);
  auto rows_of = [&](std::size_t c, Impl impl) {
    std::vector<RunMetrics> m;
    for (Scheme k : kSchemes)
      for (const Job& j : jobs)
        if (!j.at_node && j.case_index == c && j.scheme == k && j.impl == impl)
          m.push_back(j.metrics);
    return scheme_rows(m);
  };
  r.schemes = rows_of(0, o.impl);
  const double ep[3] = {r.schemes[0].m.e_p_im_bar, r.schemes[1].m.e_p_im_bar,
                        r.schemes[2].m.e_p_im_bar};
  const double ex[3] = {r.schemes[0].m.e_x_egr, r.schemes[1].m.e_x_egr, r.schemes[2].m.e_x_egr};
  r.ordering_p_im = ep[2] < ep[1] && ep[1] < ep[0];
  r.ordering_x_egr = ex[2] < ex[1] && ex[1] < ex[0];
  if (o.robustness)
    for (std::size_t c = 0; c < s.cases.size(); ++c)
      r.robustness.push_back({s.cases[c].name, rows_of(c, o.impl)});
  if (o.compare)
    for (Scheme k : kSchemes) {
      const Trace *a = nullptr, *b = nullptr, *na = nullptr, *nb = nullptr;
      for (const Job& j : jobs)
        if (j.case_index == 0 && j.scheme == k) {
          if (j.at_node)
            (j.impl == o.impl ? na : nb) = &j.trace;
          else
            (j.impl == o.impl ? a : b) = &j.trace;
        }
      r.compare.push_back({scheme_name(k), trace_difference(*a, *b), a->shadow_max_du_pct,
                           trace_difference(*na, *nb)});
    }
  if (s.node) r.node_rpm = s.node->n_e_rpm, r.node_mg = s.node->fuel_mg;
  return r;
}

// The nominal traces (CSV), the overlay plots and the tables (CSV, JSON, Markdown) into
// o.out_dir; each file's name joins r.files.
void write_study_files(const StudyOptions& o, const StudySetup& s, const std::vector<Job>& jobs,
                       std::chrono::steady_clock::time_point t0, StudyResult& r) {
  const std::string stem = "study_" + o.scenario;
  if (o.write_traces)
    for (const Job& j : jobs)
      if (j.case_index == 0 && !j.at_node) {
        const std::string f =
            o.scenario + "_" + scheme_name(j.scheme) + "_" + impl_name(j.impl) + ".csv";
        write_file_atomic(o.out_dir / f, trace_csv(j.trace));
        r.files.push_back(f);
      }
  if (o.plots) {
    std::vector<const Trace*> main_traces;
    for (Scheme k : kSchemes)
      for (const Job& j : jobs)
        if (!j.at_node && j.case_index == 0 && j.scheme == k && j.impl == o.impl)
          main_traces.push_back(&j.trace);
    const std::string a = stem + "_p_im_x_egr.png", b = stem + "_egr_vgt.png";
    plot_overlay(o.out_dir / a, o.out_dir / b, main_traces, s.scenario.plot_seconds);
    r.files.push_back(a);
    r.files.push_back(b);
  }
  const std::string csv = r.csv();
  r.files.push_back(stem + ".csv");
  r.files.push_back(stem + ".json");
  r.files.push_back(stem + ".md");
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  write_file_atomic(o.out_dir / (stem + ".csv"), csv);
  write_file_atomic(o.out_dir / (stem + ".json"), r.to_json().dump(2) + "\n");
  write_file_atomic(o.out_dir / (stem + ".md"), r.markdown());
}

}  // namespace

StudyResult run_study(const StudyOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  StudySetup s;
  setup_study(o, s);
  std::vector<Job> jobs = plan_jobs(o, s);
  run_jobs(o, s, jobs);
  StudyResult r = collect_result(o, s, jobs);
  write_study_files(o, s, jobs, t0, r);
  return r;
}

}  // namespace empc::sim
