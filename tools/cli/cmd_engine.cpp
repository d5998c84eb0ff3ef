#include <cmath>
#include <cstdio>
#include <iomanip>
#include <iostream>
#include <memory>
#include <sstream>

#include "common/atomic_file.hpp"
#include "common/error.hpp"
#include "common/progress.hpp"
#include "tools/cli/app.hpp"
#include "tools/cli/engine_options.hpp"
#include "tools/engine/engine_plant.hpp"
#include "tools/engine/engine_steady.hpp"
#include "tools/engine/engine_trace.hpp"
#include "tools/engine/full_load.hpp"
#include "tools/engine/linearise.hpp"
#include "tools/engine/open_loop.hpp"
#include "tools/engine/whtc.hpp"
#include "tools/plot/plot.hpp"

namespace empc::cli {

namespace {

using engine::EngineParameters;

struct OperatingPoint {
  double ne = 1500, fuel = 110, egr = 80, vgt = 75;
};

void add_operating_point(CLI::App* sub, OperatingPoint& op) {
  sub->add_option("--ne", op.ne, "Engine speed [rpm]")->required();
  sub->add_option("--fuel", op.fuel, "Fuel injection [mg/cycle/cylinder]")->required();
  sub->add_option("--egr", op.egr, "EGR valve [% open]")->required();
  sub->add_option("--vgt", op.vgt, "VGT position [% open]")->required();
}

grids::PlantInputs checked(const OperatingPoint& op, const EngineParameters& p) {
  const engine::InputRanges& r = p.ranges;
  check_range("--ne", op.ne, r.n_e_min, r.n_e_max);
  check_range("--fuel", op.fuel, 0, r.u_delta_max);
  check_range("--egr", op.egr, r.u_egr_min, r.u_egr_max);
  check_range("--vgt", op.vgt, r.u_vgt_min, r.u_vgt_max);
  return {op.ne, op.fuel, op.egr, op.vgt};
}

nlohmann::json outputs_json(const grids::PlantOutputs& y) {
  return {{"p_im_Pa", y.p_im_Pa},
          {"p_em_Pa", y.p_em_Pa},
          {"x_egr", y.x_egr},
          {"W_c_kg_s", y.W_c_kg_s},
          {"W_egr_kg_s", y.W_egr_kg_s},
          {"lambda_O", y.lambda_O},
          {"omega_t_rad_s", y.omega_t_rad_s},
          {"M_e_Nm", y.M_e_Nm}};
}

void register_steady(CLI::App* engine_cmd) {
  auto o = std::make_shared<CommonOptions>();
  auto op = std::make_shared<OperatingPoint>();
  CLI::App* sub = engine_cmd->add_subcommand(
      "steady", "The equilibrium of the engine model for constant inputs");
  add_operating_point(sub, *op);
  add_common(sub, *o);
  sub->callback([o, op] {
    const EngineParameters p = load_engine(*o);
    const grids::PlantInputs u = checked(*op, p);
    const engine::EngineSteadyState model(p);
    const engine::SteadyResult r = model.solve(u);
    const grids::PlantOutputs y = engine::to_outputs(r.s);
    Output out(o->json);
    nlohmann::json j = outputs_json(y);
    j["converged"] = r.converged;
    j["mass_balance_intake_rel"] = r.mass_balance_intake;
    j["mass_balance_exhaust_rel"] = r.mass_balance_exhaust;
    j["newton_iterations"] = r.newton_iterations;
    j["simulated_seconds"] = r.simulated_seconds;
    j["inputs"] = {{"n_e_rpm", u.n_e_rpm},
                   {"u_delta_mg", u.u_delta_mg},
                   {"u_egr_pct", u.u_egr_pct},
                   {"u_vgt_pct", u.u_vgt_pct}};
    std::ostream& t = out.text();
    t << std::setprecision(6) << "steady state at n_e " << u.n_e_rpm << " rpm, u_delta "
      << u.u_delta_mg << " mg, u_egr " << u.u_egr_pct << " %, u_vgt " << u.u_vgt_pct << " %"
      << (r.converged ? "" : "  (NOT CONVERGED)") << "\n"
      << "  p_im     " << y.p_im_Pa << " Pa\n"
      << "  p_em     " << y.p_em_Pa << " Pa\n"
      << "  x_egr    " << y.x_egr << "\n"
      << "  W_c      " << y.W_c_kg_s << " kg/s\n"
      << "  W_egr    " << y.W_egr_kg_s << " kg/s\n"
      << "  lambda_O " << y.lambda_O << "\n"
      << "  omega_t  " << y.omega_t_rad_s << " rad/s\n"
      << "  M_e      " << y.M_e_Nm << " Nm\n"
      << "  mass balance (relative): intake " << r.mass_balance_intake << ", exhaust "
      << r.mass_balance_exhaust << "\n";
    out.emit(j);
    if (!r.converged) throw Exit(kExitFailure, "empc engine steady: no equilibrium found");
  });
}

struct StepOptions {
  OperatingPoint op;
  double to_vgt = NAN, to_egr = NAN, at = 1, seconds = 10;
  std::string out = "step.csv";
  bool no_plot = false;
};

void register_step(CLI::App* engine_cmd) {
  auto o = std::make_shared<CommonOptions>();
  auto so = std::make_shared<StepOptions>();
  CLI::App* sub = engine_cmd->add_subcommand(
      "step", "An actuator step from a steady state, written as a 20 ms CSV and a PNG plot");
  add_operating_point(sub, so->op);
  sub->add_option("--to-vgt", so->to_vgt, "VGT position after the step [% open]")->required();
  sub->add_option("--to-egr", so->to_egr, "EGR valve after the step [% open] (default: unchanged)");
  sub->add_option("--at", so->at, "Step time [s]")->capture_default_str();
  sub->add_option("--seconds", so->seconds, "Length of the run [s]")->capture_default_str();
  sub->add_option("-o,--output", so->out, "CSV file (the PNG goes beside it)")
      ->capture_default_str();
  sub->add_flag("--no-plot", so->no_plot, "Skip the PNG");
  add_common(sub, *o);
  sub->callback([o, so] {
    const EngineParameters p = load_engine(*o);
    engine::StepSpec spec;
    spec.from = checked(so->op, p);
    OperatingPoint to_op = so->op;
    to_op.vgt = so->to_vgt;
    if (!std::isnan(so->to_egr)) to_op.egr = so->to_egr;
    check_range("--to-vgt", to_op.vgt, p.ranges.u_vgt_min, p.ranges.u_vgt_max);
    check_range("--to-egr", to_op.egr, p.ranges.u_egr_min, p.ranges.u_egr_max);
    spec.to = checked(to_op, p);
    check_range("--seconds", so->seconds, 0.02, 3600);
    check_range("--at", so->at, 0, so->seconds);
    spec.at_s = so->at;
    spec.seconds = so->seconds;
    engine::EnginePlant plant(p);
    const std::vector<engine::TraceRow> rows = engine::run_step(plant, spec);
    const std::filesystem::path csv(so->out);
    engine::write_trace_csv(csv, rows);
    std::filesystem::path png = csv;
    png.replace_extension(".png");
    std::string plot_error;
    if (!so->no_plot) try {
        std::ostringstream title;
        title << "step at " << spec.at_s << " s: u_vgt " << spec.from.u_vgt_pct << " -> "
              << spec.to.u_vgt_pct << " %, u_egr " << spec.from.u_egr_pct << " -> "
              << spec.to.u_egr_pct << " % (n_e " << spec.from.n_e_rpm << " rpm, u_delta "
              << spec.from.u_delta_mg << " mg)";
        engine::plot_trace(png, title.str(), rows);
      } catch (const InputError& e) {
        // The CSV is the result; a missing or failing gnuplot only costs the picture.
        plot_error = e.what();
        std::cerr << "empc engine step: warning: no plot: " << plot_error << "\n";
      }
    const bool plotted = !so->no_plot && plot_error.empty();
    const grids::PlantOutputs& y0 = rows.front().y;
    const grids::PlantOutputs& y1 = rows.back().y;
    double wc_min = y0.W_c_kg_s, wc_max = y0.W_c_kg_s;
    for (const auto& r : rows) {
      if (r.t_s < spec.at_s) continue;
      wc_min = std::min(wc_min, r.y.W_c_kg_s);
      wc_max = std::max(wc_max, r.y.W_c_kg_s);
    }
    Output out(o->json);
    out.text() << std::setprecision(6) << "wrote " << csv.string() << " (" << rows.size()
               << " rows)" << (plotted ? " and " + png.string() : "") << "\n"
               << "  W_c: start " << y0.W_c_kg_s << ", end " << y1.W_c_kg_s << ", min " << wc_min
               << ", max " << wc_max << " kg/s\n"
               << "  p_im: start " << y0.p_im_Pa << ", end " << y1.p_im_Pa << " Pa\n";
    out.emit({{"csv", csv.string()},
              {"png", plotted ? png.string() : ""},
              {"plot_error", plot_error},
              {"rows", rows.size()},
              {"start", outputs_json(y0)},
              {"end", outputs_json(y1)},
              {"W_c_min_kg_s", wc_min},
              {"W_c_max_kg_s", wc_max}});
  });
}

nlohmann::json gtr4_json(const engine::Gtr4Speeds& g) {
  return {{"n_idle_rpm", g.n_idle},   {"n_lo_rpm", g.n_lo},
          {"n_pref_rpm", g.n_pref},   {"n_hi_rpm", g.n_hi},
          {"n_95h_rpm", g.n_95h},     {"P_max_kW", g.P_max_kW},
          {"n_P_max_rpm", g.n_P_max}, {"M_max_Nm", g.M_max_Nm},
          {"n_M_max_rpm", g.n_M_max}, {"capped_at_top", g.capped_at_top}};
}

void register_fullload(CLI::App* engine_cmd) {
  auto o = std::make_shared<CommonOptions>();
  auto idle = std::make_shared<double>(600);
  auto step = std::make_shared<double>(50);
  auto png = std::make_shared<std::string>();
  CLI::App* sub = engine_cmd->add_subcommand(
      "fullload", "The full-load torque curve (NLopt, lambda >= 1.2) and the GTR 4 speeds");
  sub->add_option("--idle", *idle, "Idle speed n_idle [rpm]")->capture_default_str();
  sub->add_option("--step", *step, "Speed step of the curve [rpm]")->capture_default_str();
  sub->add_option("--plot", *png, "Also plot torque and power over speed to this PNG");
  add_common(sub, *o);
  sub->callback([o, idle, step, png] {
    const EngineParameters p = load_engine(*o);
    check_range("--idle", *idle, p.ranges.n_e_min, p.ranges.n_e_max);
    check_range("--step", *step, 1, p.ranges.n_e_max - p.ranges.n_e_min);
    engine::FullLoadOptions fo;
    fo.n_min = p.ranges.n_e_min;
    fo.n_max = p.ranges.n_e_max;
    fo.n_step = *step;
    const engine::FullLoadCurve curve = engine::compute_full_load(p, fo);
    const engine::Gtr4Speeds g = engine::gtr4_speeds(curve, *idle);
    Output out(o->json);
    std::ostream& t = out.text();
    t << "full-load curve (lambda >= " << fo.lambda_min << ", u_delta <= " << p.ranges.u_delta_max
      << " mg)\n"
      << "  n_e[rpm]  M_e[Nm]   P[kW]  u_delta[mg] u_egr[%] u_vgt[%] lambda  p_im[kPa] "
         "p_em[kPa] omega_t[rad/s]\n";
    nlohmann::json pts = nlohmann::json::array();
    bool all = true;
    for (const auto& pt : curve.points()) {
      all = all && pt.converged;
      char buf[256];
      std::snprintf(
          buf, sizeof buf, "  %7.0f %8.1f %7.1f %10.2f %8.2f %8.2f %7.3f %9.1f %9.1f %10.0f%s\n",
          pt.n_rpm, pt.M_e_Nm, pt.P_kW, pt.u_delta_mg, pt.u_egr_pct, pt.u_vgt_pct, pt.lambda,
          pt.p_im_Pa / 1e3, pt.p_em_Pa / 1e3, pt.omega_t_rad_s, pt.converged ? "" : "  (failed)");
      t << buf;
      pts.push_back({{"n_e_rpm", pt.n_rpm},
                     {"M_e_Nm", pt.M_e_Nm},
                     {"P_kW", pt.P_kW},
                     {"u_delta_mg", pt.u_delta_mg},
                     {"u_egr_pct", pt.u_egr_pct},
                     {"u_vgt_pct", pt.u_vgt_pct},
                     {"lambda", pt.lambda},
                     {"p_im_Pa", pt.p_im_Pa},
                     {"p_em_Pa", pt.p_em_Pa},
                     {"omega_t_rad_s", pt.omega_t_rad_s},
                     {"converged", pt.converged},
                     {"steady_states", pt.evaluations}});
    }
    t << std::setprecision(5) << "GTR 4 speeds: n_idle " << g.n_idle << ", n_lo " << g.n_lo
      << ", n_pref " << g.n_pref << ", n_hi " << g.n_hi << ", n_95h " << g.n_95h << " rpm\n"
      << "  maximum power " << g.P_max_kW << " kW at " << g.n_P_max << " rpm, maximum torque "
      << g.M_max_Nm << " Nm at " << g.n_M_max << " rpm\n";
    for (const auto& c : g.capped_at_top)
      t << "  note: " << c << " is the top of the model's speed range (power is still above its "
        << "level there)\n";
    if (!png->empty()) {
      plot::Series torque{"full-load torque [Nm]", {}, {}}, power{"power [kW]", {}, {}};
      plot::Series marks{"n_idle, n_lo, n_pref, n_hi [rpm]", {}, {}, "points"};
      for (const auto& pt : curve.points()) {
        torque.x.push_back(pt.n_rpm);
        torque.y.push_back(pt.M_e_Nm);
        power.x.push_back(pt.n_rpm);
        power.y.push_back(pt.P_kW);
      }
      for (double n : {g.n_idle, g.n_lo, g.n_pref, g.n_hi}) {
        marks.x.push_back(n);
        marks.y.push_back(curve.power_kW_at(n));
      }
      plot::lines(
          *png, "full-load curve (lambda >= 1.2) and GTR 4 speeds",
          {{"torque", "n_e [rpm]", "Nm", {torque}}, {"power", "n_e [rpm]", "kW", {power, marks}}});
      t << "wrote " << *png << "\n";
    }
    out.emit({{"curve", pts}, {"gtr4", gtr4_json(g)}, {"lambda_min", fo.lambda_min}});
    if (!all) throw Exit(kExitFailure, "empc engine fullload: some speeds failed");
  });
}

struct CycleOptions {
  std::string cycle_file, out = "whtc.csv";
  double idle = 600;
};

void register_cycle(CLI::App* engine_cmd) {
  auto o = std::make_shared<CommonOptions>();
  auto co = std::make_shared<CycleOptions>();
  CLI::App* cycle =
      engine_cmd->add_subcommand("cycle", "Drive cycles de-normalised for the engine");
  cycle->require_subcommand(1);
  CLI::App* sub = cycle->add_subcommand(
      "whtc", "WHTC as 20 ms series of speed, torque and the fuel that gives it");
  sub->add_option("--cycle", co->cycle_file, "Normalised cycle CSV (default: the shipped WHTC)");
  sub->add_option("-o,--output", co->out, "Output CSV")->capture_default_str();
  sub->add_option("--idle", co->idle, "Idle speed n_idle [rpm]")->capture_default_str();
  add_common(sub, *o);
  sub->callback([o, co] {
    const EngineParameters p = load_engine(*o);
    check_range("--idle", co->idle, p.ranges.n_e_min, p.ranges.n_e_max);
    const engine::DriveCycle c = engine::make_whtc(p, co->cycle_file, co->idle);
    write_file_atomic(co->out, engine::drive_cycle_csv(c));
    double work_pos = 0, t_max = 0;
    long motoring = 0;
    for (std::size_t k = 0; k < c.size(); ++k) {
      if (c.torque_Nm[k] > 0) work_pos += c.torque_Nm[k] * c.n_e_rpm[k] * M_PI / 30 * c.dt_s;
      t_max = std::max(t_max, c.torque_Nm[k]);
      motoring += c.motoring[k];
    }
    Output out(o->json);
    out.text() << std::setprecision(5) << "wrote " << co->out << ": " << c.size() << " rows at "
               << c.dt_s * 1000 << " ms, " << motoring << " motoring (fuel cut)\n"
               << "  GTR 4 speeds: n_idle " << c.speeds.n_idle << ", n_lo " << c.speeds.n_lo
               << ", n_pref " << c.speeds.n_pref << ", n_hi " << c.speeds.n_hi << " rpm\n"
               << "  positive work " << work_pos / 3.6e6 << " kWh, peak torque " << t_max
               << " Nm\n";
    out.emit({{"csv", co->out},
              {"rows", c.size()},
              {"dt_s", c.dt_s},
              {"motoring_rows", motoring},
              {"gtr4", gtr4_json(c.speeds)},
              {"positive_work_kWh", work_pos / 3.6e6},
              {"peak_torque_Nm", t_max}});
  });
}

}  // namespace

void register_engine(CLI::App& app) {
  CLI::App* engine_cmd = app.add_subcommand(
      "engine", "The diesel engine model: steady states, steps, full load, WHTC");
  engine_cmd->require_subcommand(1);
  register_steady(engine_cmd);
  register_step(engine_cmd);
  register_fullload(engine_cmd);
  register_cycle(engine_cmd);
}

}  // namespace empc::cli
