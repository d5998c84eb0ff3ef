#include <cmath>
#include <iomanip>
#include <iostream>
#include <memory>
#include <sstream>

#include "common/error.hpp"
#include "tools/cli/app.hpp"
#include "tools/engine/engine_plant.hpp"
#include "tools/engine/engine_steady.hpp"
#include "tools/engine/engine_trace.hpp"

namespace empc::cli {

namespace {

using engine::EngineParameters;

struct CommonOptions {
  std::string engine_file;
  bool json = false;
};

void add_common(CLI::App* sub, CommonOptions& o) {
  sub->add_option("--engine", o.engine_file,
                  "Engine parameter file (default: the shipped data/engine/"
                  "wahlstrom_eriksson_2011.json)");
  sub->add_flag("--json", o.json, "Print one JSON object on stdout");
}

EngineParameters load(const CommonOptions& o) {
  return engine::load_engine_parameters(o.engine_file.empty()
                                            ? engine::default_engine_parameter_path()
                                            : std::filesystem::path(o.engine_file));
}

// Out-of-range or non-finite inputs are a usage error at the command line (the plant would clamp).
void check_range(const std::string& option, double v, double lo, double hi) {
  if (!std::isfinite(v) || v < lo || v > hi) {
    std::ostringstream m;
    m << "empc engine: " << option << " " << v << " is out of range: expected a finite value in ["
      << lo << ", " << hi << "]";
    throw Exit(kExitUsage, m.str());
  }
}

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
    const EngineParameters p = load(*o);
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
    const EngineParameters p = load(*o);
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

}  // namespace

void register_engine(CLI::App& app) {
  CLI::App* engine_cmd = app.add_subcommand(
      "engine", "The diesel engine model: steady states, steps, full load, WHTC");
  engine_cmd->require_subcommand(1);
  register_steady(engine_cmd);
  register_step(engine_cmd);
}

void register_bench_engine(CLI::App& bench) {
  register_pending(bench, "engine", "The engine model's real-time factor on WHTC", 4);
}

}  // namespace empc::cli
