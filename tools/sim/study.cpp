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

struct Case {
  std::string name;
  std::vector<ParameterScale> scales;
  bool noise = false;
};

std::vector<Case> robustness_cases(double f) {
  char up[32], down[32];
  std::snprintf(up, sizeof up, " +%.0f%%", 100 * f);
  std::snprintf(down, sizeof down, " -%.0f%%", 100 * f);
  std::vector<Case> cases;
  for (const char* p : {"A_vgtmax", "A_egrmax", "eta_tmmax"}) {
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

std::string fmt(const char* f, double v) {
  if (!std::isfinite(v)) return "n/a";
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

std::string signed_pct(double v) {
  if (!std::isfinite(v)) return "n/a";
  char b[32];
  std::snprintf(b, sizeof b, "%+.1f %%", v);
  return b;
}

void table_markdown(std::ostringstream& o, const std::vector<SchemeRow>& rows) {
  o << "| scheme | e_p_im [bar] | vs FB | e_x_egr [-] | vs FB | smoke lambda<min [s] | "
       "p_im>max [s] | p_em>max [s] | min lambda | VGT excursion [%] | VGT open [s] | "
       "travel EGR [%] | travel VGT [%] | travel EGR [%/s] | travel VGT [%/s] | "
       "osc. EGR settled [%] | osc. VGT settled [%] | theta clamped | QP failed |\n";
  o << "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const SchemeRow& r : rows) {
    const bool ref = r.scheme == "fb";
    o << "| " << r.title << " | " << fmt("%.4f", r.m.e_p_im_bar) << " | "
      << (ref ? "(reference)" : signed_pct(r.d_e_p_im_pct)) << " | " << fmt("%.4f", r.m.e_x_egr)
      << " | " << (ref ? "(reference)" : signed_pct(r.d_e_x_egr_pct)) << " | "
      << fmt("%.2f", r.m.smoke_s) << " | " << fmt("%.2f", r.m.p_im_over_s) << " | "
      << fmt("%.2f", r.m.p_em_over_s) << " | " << fmt("%.2f", r.m.lambda_min_seen) << " | "
      << fmt("%.1f", r.m.vgt_excursion_pct) << " | " << fmt("%.2f", r.m.vgt_open_s) << " | "
      << fmt("%.0f", r.m.travel_egr_pct) << " | " << fmt("%.0f", r.m.travel_vgt_pct) << " | "
      << fmt("%.1f", r.m.travel_egr_pct_per_s) << " | " << fmt("%.1f", r.m.travel_vgt_pct_per_s)
      << " | " << fmt("%.2f", r.m.osc_egr_pct) << " | " << fmt("%.2f", r.m.osc_vgt_pct) << " | "
      << r.m.theta_clamped << " | " << r.m.qp_failed << " |\n";
  }
}

nlohmann::json rows_json(const std::vector<SchemeRow>& rows) {
  nlohmann::json a = nlohmann::json::array();
  for (const SchemeRow& r : rows) {
    nlohmann::json j = metrics_json(r.m);
    j["scheme"] = r.scheme;
    j["title"] = r.title;
    j["d_e_p_im_pct"] = std::isfinite(r.d_e_p_im_pct) ? nlohmann::json(r.d_e_p_im_pct) : nullptr;
    j["d_e_x_egr_pct"] = std::isfinite(r.d_e_x_egr_pct) ? nlohmann::json(r.d_e_x_egr_pct) : nullptr;
    a.push_back(j);
  }
  return a;
}

std::string rows_csv(const std::string& case_name, const std::vector<SchemeRow>& rows,
                     bool header) {
  std::string out;
  if (header)
    out +=
        "case,scheme,e_p_im_bar,d_e_p_im_pct,e_x_egr,d_e_x_egr_pct,smoke_s,p_im_over_s,"
        "p_em_over_s,lambda_min_seen,vgt_excursion_pct,vgt_open_s,travel_egr_pct,"
        "travel_vgt_pct,theta_clamped_samples,qp_failed_samples,travel_egr_pct_per_s,"
        "travel_vgt_pct_per_s,osc_egr_pct,osc_vgt_pct\n";
  char b[512];
  for (const SchemeRow& r : rows) {
    std::snprintf(b, sizeof b,
                  "\"%s\",%s,%.6f,%.3f,%.6f,%.3f,%.3f,%.3f,%.3f,%.4f,%.3f,%.3f,%.2f,"
                  "%.2f,%ld,%ld,%.3f,%.3f,%.4f,%.4f\n",
                  case_name.c_str(), r.scheme.c_str(), r.m.e_p_im_bar, r.d_e_p_im_pct, r.m.e_x_egr,
                  r.d_e_x_egr_pct, r.m.smoke_s, r.m.p_im_over_s, r.m.p_em_over_s,
                  r.m.lambda_min_seen, r.m.vgt_excursion_pct, r.m.vgt_open_s, r.m.travel_egr_pct,
                  r.m.travel_vgt_pct, r.m.theta_clamped, r.m.qp_failed, r.m.travel_egr_pct_per_s,
                  r.m.travel_vgt_pct_per_s, r.m.osc_egr_pct, r.m.osc_vgt_pct);
    out += b;
  }
  return out;
}

}  // namespace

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

EngineLimits grid_limits(const grids::Grid& grid) {
  EngineLimits lim;
  std::vector<fs::path> candidates;
  if (grid.provenance.is_object() && grid.provenance.contains("config") &&
      grid.provenance["config"].is_string())
    candidates.emplace_back(grid.provenance["config"].get<std::string>());
  candidates.push_back(fs::path(EMPC_SOURCE_DIR) / "data" / "config" / "grid.json");
  for (const fs::path& p : candidates) {
    std::error_code ec;
    if (p.empty() || !fs::is_regular_file(p, ec)) continue;
    try {
      const grids::GridConfig c = grids::load_grid_config(p);
      lim.lambda_min = c.limits.lambda_min;
      lim.p_im_max_bar = c.limits.p_im_max_bar;
      lim.p_em_max_bar = c.calibration.p_em_max_bar;
      return lim;
    } catch (const InputError&) {
      continue;  // a config that moved or changed: try the next
    }
  }
  return lim;
}

nlohmann::json StudyResult::to_json() const {
  nlohmann::json j = {{"scenario", scenario},
                      {"impl", impl},
                      {"smoke_limiter_lambda", smoke_limiter_lambda},
                      {"schemes", rows_json(schemes)},
                      {"paper_ordering", {{"p_im", ordering_p_im}, {"x_egr", ordering_x_egr}}},
                      {"files", files},
                      {"seconds", seconds}};
  if (!compare.empty()) {
    nlohmann::json c = nlohmann::json::array();
    for (const CompareRow& r : compare)
      c.push_back({{"scheme", r.scheme},
                   {"p_im_bar", r.d.p_im_bar},
                   {"x_egr", r.d.x_egr},
                   {"u_egr_pct", r.d.u_egr_pct},
                   {"u_vgt_pct", r.d.u_vgt_pct},
                   {"max", r.d.max_any()},
                   {"same_inputs_du_pct", r.same_inputs_du_pct},
                   {"node",
                    {{"p_im_bar", r.node.p_im_bar},
                     {"x_egr", r.node.x_egr},
                     {"u_egr_pct", r.node.u_egr_pct},
                     {"u_vgt_pct", r.node.u_vgt_pct},
                     {"max", r.node.max_any()}}}});
    j["explicit_vs_online"] = c;
    j["compare_node"] = {{"n_e_rpm", node_rpm}, {"fuel_mg", node_mg}};
  }
  if (!smoke_floor.empty()) {
    nlohmann::json c = nlohmann::json::array();
    for (const SmokeFloorRow& f : smoke_floor)
      c.push_back({{"rule", f.rule},
                   {"smoke_s", f.m.smoke_s},
                   {"lambda_min_seen", std::isfinite(f.m.lambda_min_seen)
                                           ? nlohmann::json(f.m.lambda_min_seen)
                                           : nlohmann::json()}});
    j["smoke_floor"] = c;
  }
  if (!robustness.empty()) {
    nlohmann::json c = nlohmann::json::array();
    for (const RobustCase& r : robustness)
      c.push_back({{"case", r.name}, {"schemes", rows_json(r.schemes)}});
    j["robustness"] = c;
  }
  return j;
}

std::string StudyResult::markdown() const {
  std::ostringstream o;
  o << "# Closed-loop study: " << scenario << " (" << impl << " controllers)\n\n";
  o << "Mean absolute tracking errors as in the paper's Table 1, the change against FB MPC only, "
       "time beyond each engine limit, the largest VGT excursion from u_ss(rho), actuator "
       "travel.\n\n";
  table_markdown(o, schemes);
  o << "\nOn the fuelled samples only (a fuel cut empties the exhaust of burnt gas): ";
  for (const SchemeRow& r : schemes)
    o << r.scheme << " e_p_im " << fmt("%.4f", r.m.e_p_im_bar_fuelled) << " bar, e_x_egr "
      << fmt("%.4f", r.m.e_x_egr_fuelled) << (r.scheme == "mpc-ff" ? ".\n" : "; ");
  if (smoke_limiter_lambda > 0) {
    o << "\nWith the smoke limiter (fuel at most what gives lambda_O = "
      << fmt("%.2f", smoke_limiter_lambda) << "): ";
    for (const SchemeRow& r : schemes)
      o << r.scheme << " fuel limited " << fmt("%.1f", r.m.fuel_limited_s) << " s, "
        << fmt("%.2f", r.m.fuel_deficit_pct) << " % of the fuel withheld"
        << (r.scheme == "mpc-ff" ? ".\n" : "; ");
  }
  o << "\nPaper's ordering (FF MPC + FB < LUT FF + FB < FB only): p_im "
    << (ordering_p_im ? "holds" : "does NOT hold") << ", x_egr "
    << (ordering_x_egr ? "holds" : "does NOT hold") << ".\n";
  if (!smoke_floor.empty()) {
    o << "\n## The smoke floor\n\nThe scenario with no controller: the EGR valve shut (the "
         "cylinders get only fresh air) and the VGT held by a fixed rule. The time below the "
         "smoke limit left here is the turbocharger's lag after tip-ins, which no air-path "
         "controller removes; only a smoke limiter on the fuel does.\n\n| rule | smoke [s] | "
         "min lambda |\n|---|---|---|\n";
    for (const SmokeFloorRow& f : smoke_floor)
      o << "| " << f.rule << " | " << fmt("%.1f", f.m.smoke_s) << " | "
        << fmt("%.2f", f.m.lambda_min_seen) << " |\n";
  }
  if (!compare.empty()) {
    o << "\n## Explicit against online\n\nLargest differences: between the two closed-loop "
         "trajectories on the scenario; between the commands when the other implementation gets "
         "the same inputs step by step (the laws' own difference, not amplified by the loop); "
         "between the two closed loops held at the grid node "
      << fmt("%.0f", node_rpm) << " rpm, " << fmt("%.1f", node_mg)
      << " mg with set-point steps (20 s; the goal is 1e-6).\n\n"
         "| scheme | p_im [bar] | x_egr [-] | u_egr [%] | u_vgt [%] | same inputs: u [%] | "
         "at the node: any |\n|---|---|---|---|---|---|---|\n";
    for (const CompareRow& r : compare)
      o << "| " << r.scheme << " | " << fmt("%.3g", r.d.p_im_bar) << " | " << fmt("%.3g", r.d.x_egr)
        << " | " << fmt("%.3g", r.d.u_egr_pct) << " | " << fmt("%.3g", r.d.u_vgt_pct) << " | "
        << fmt("%.3g", r.same_inputs_du_pct) << " | " << fmt("%.3g", r.node.max_any()) << " |\n";
  }
  if (!robustness.empty()) {
    o << "\n## Robustness\n\nControllers of the nominal grid on perturbed engines and with "
         "measurement noise.\n\n| case | scheme | e_p_im [bar] | vs FB | e_x_egr [-] | vs FB | "
         "smoke [s] | VGT excursion [%] | VGT open [s] |\n|---|---|---|---|---|---|---|---|---|\n";
    for (const RobustCase& c : robustness)
      for (const SchemeRow& r : c.schemes)
        o << "| " << c.name << " | " << r.scheme << " | " << fmt("%.4f", r.m.e_p_im_bar) << " | "
          << (r.scheme == "fb" ? "" : signed_pct(r.d_e_p_im_pct)) << " | "
          << fmt("%.4f", r.m.e_x_egr) << " | "
          << (r.scheme == "fb" ? "" : signed_pct(r.d_e_x_egr_pct)) << " | "
          << fmt("%.2f", r.m.smoke_s) << " | " << fmt("%.1f", r.m.vgt_excursion_pct) << " | "
          << fmt("%.2f", r.m.vgt_open_s) << " |\n";
  }
  if (!files.empty()) {
    o << "\n## Files\n\n";
    for (const std::string& f : files) o << "- [" << f << "](" << f << ")\n";
  }
  return o.str();
}

StudyResult run_study(const StudyOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  const grids::Grid grid = o.weights.empty()
                               ? grids::load_grid(o.grid)
                               : grids::with_weights(grids::load_grid(o.grid), o.weights);
  fs::path engine_file = o.engine;
  if (engine_file.empty()) engine_file = engine::default_engine_parameter_path();
  const engine::EngineParameters nominal = engine::load_engine_parameters(engine_file);
  const Scenario scenario = make_scenario(o.scenario, nominal, o.cycle, grid.dt_s, "--scenario",
                                          ScenarioContext{&grid, o.seed});
  const EngineLimits limits = o.limits ? *o.limits : grid_limits(grid);

  const bool need_blob = o.impl == Impl::Explicit || o.compare;
  std::vector<std::uint8_t> blob;
  if (need_blob) {
    if (o.blob.empty())
      throw InputError("study: the explicit controllers need a blob (--blob, from empc compile)");
    blob = read_blob_file(o.blob.string());
  }
  const bool need_online = o.impl != Impl::Explicit || o.compare;
  std::unique_ptr<OnlineGrid> online;
  if (need_online) online = std::make_unique<OnlineGrid>(build_online_grid(grid, o.formulation));
  const Impl other = o.impl == Impl::Explicit ? Impl::Online : Impl::Explicit;

  std::vector<Case> cases = {{"nominal", {}, false}};
  if (o.robustness)
    for (Case& c : robustness_cases(o.perturbation)) cases.push_back(c);
  std::vector<engine::EngineParameters> params;
  for (const Case& c : cases) params.push_back(scale_parameters(nominal, c.scales));

  // The compare's held runs: 20 s at one node with set-point steps the engine can follow. (Steps
  // it cannot follow, e.g. p_im down 0.05 bar at low load with the VGT already at its limit,
  // saturate both actuators; the saturated loop oscillates and grows a 1e-12 difference of the
  // laws into 4e-3 within 20 s.)
  // Only with compare (and a scenario to take the median of).
  const grids::GridPoint* node =
      o.compare && scenario.size() > 0 ? &compare_node(grid, scenario) : nullptr;
  const Scenario held = node ? node_scenario(node->n_e_rpm, node->fuel_mg, 20,
                                             {{0.02, 0.0}, {0.02, 0.01}, {-0.02, -0.01}}, grid.dt_s)
                             : Scenario{};

  std::vector<Job> jobs;
  for (std::size_t c = 0; c < cases.size(); ++c)
    for (Scheme s : kSchemes) jobs.push_back({c, s, o.impl, false, c == 0 && o.compare, {}, {}});
  if (o.compare)
    for (Scheme s : kSchemes) {
      jobs.push_back({0, s, other, false, false, {}, {}});
      for (Impl i : {o.impl, other}) jobs.push_back({0, s, i, true, false, {}, {}});
    }
  const auto controller = [&](Impl impl) {
    return impl == Impl::Explicit ? make_explicit_controller(blob, o.blob.string())
                                  : make_online_controller(*online, impl);
  };

  Progress progress("study " + o.scenario,
                    static_cast<long>(jobs.size()) * static_cast<long>(scenario.duration_s()),
                    "s simulated", o.quiet);
  parallel_for(
      jobs.size(),
      [&](std::size_t i) {
        Job& j = jobs[i];
        engine::EnginePlant plant(params[j.case_index]);
        std::unique_ptr<LoopController> ctrl = controller(j.impl), shadow;
        LoopOptions lo;
        if (!j.at_node) lo.progress = &progress;
        if (!j.at_node) lo.smoke_limiter_lambda = o.smoke_limiter_lambda;
        if (j.shadowed) {
          shadow = controller(other);
          lo.shadow = shadow.get();
        }
        if (cases[j.case_index].noise) {
          lo.noise_sd = o.noise_sd;
          lo.noise_seed = 1000 + static_cast<unsigned long>(j.scheme);
        }
        j.trace = run_closed_loop(grid, plant, *ctrl, j.scheme, j.at_node ? held : scenario, lo);
        j.trace.impl = impl_name(j.impl);
        j.metrics = run_metrics(j.trace, limits, scenario.dt_s,
                                online ? online->skeleton.u_max[1] : 100.0, actuator_range(grid));
        if (j.case_index > 0) j.trace.rows = {};  // only the metrics of robustness runs are kept
      },
      o.threads);
  progress.finish();

  StudyResult r;
  r.scenario = o.scenario;
  r.impl = impl_name(o.impl);
  r.smoke_limiter_lambda = o.smoke_limiter_lambda;
  if (o.smoke_floor) r.smoke_floor = smoke_floor(grid, nominal, scenario, limits);
  auto rows_of = [&](std::size_t c, Impl impl) {
    std::vector<RunMetrics> m;
    for (Scheme s : kSchemes)
      for (const Job& j : jobs)
        if (!j.at_node && j.case_index == c && j.scheme == s && j.impl == impl)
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
    for (std::size_t c = 0; c < cases.size(); ++c)
      r.robustness.push_back({cases[c].name, rows_of(c, o.impl)});

  std::vector<const Trace*> main_traces;
  for (Scheme s : kSchemes)
    for (const Job& j : jobs)
      if (!j.at_node && j.case_index == 0 && j.scheme == s && j.impl == o.impl)
        main_traces.push_back(&j.trace);
  if (o.compare)
    for (Scheme s : kSchemes) {
      const Trace *a = nullptr, *b = nullptr, *na = nullptr, *nb = nullptr;
      for (const Job& j : jobs)
        if (j.case_index == 0 && j.scheme == s) {
          if (j.at_node)
            (j.impl == o.impl ? na : nb) = &j.trace;
          else
            (j.impl == o.impl ? a : b) = &j.trace;
        }
      r.compare.push_back({scheme_name(s), trace_difference(*a, *b), a->shadow_max_du_pct,
                           trace_difference(*na, *nb)});
    }
  if (node) r.node_rpm = node->n_e_rpm, r.node_mg = node->fuel_mg;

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
    const std::string a = stem + "_p_im_x_egr.png", b = stem + "_egr_vgt.png";
    plot_overlay(o.out_dir / a, o.out_dir / b, main_traces, scenario.plot_seconds);
    r.files.push_back(a);
    r.files.push_back(b);
  }
  std::string csv = rows_csv("nominal", r.schemes, true);
  for (std::size_t c = 1; c < r.robustness.size(); ++c)
    csv += rows_csv(r.robustness[c].name, r.robustness[c].schemes, false);
  r.files.push_back(stem + ".csv");
  r.files.push_back(stem + ".json");
  r.files.push_back(stem + ".md");
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  write_file_atomic(o.out_dir / (stem + ".csv"), csv);
  write_file_atomic(o.out_dir / (stem + ".json"), r.to_json().dump(2) + "\n");
  write_file_atomic(o.out_dir / (stem + ".md"), r.markdown());
  return r;
}

}  // namespace empc::sim
