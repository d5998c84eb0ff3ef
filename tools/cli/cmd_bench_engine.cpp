// `empc bench engine`: the engine model on the open-loop WHTC: real-time factor, RHS calls per
// simulated second and sample, and the stiffness along the cycle (the model's eigenvalues at the
// steady states of the cycle's inputs), which bounds the explicit stepper's step.
#include <algorithm>
#include <cmath>
#include <iomanip>
#include <iostream>
#include <memory>

#include "common/error.hpp"
#include "tools/cli/app.hpp"
#include "tools/cli/engine_options.hpp"
#include "tools/engine/engine_plant.hpp"
#include "tools/engine/engine_steady.hpp"
#include "tools/engine/linearise.hpp"
#include "tools/engine/open_loop.hpp"
#include "tools/engine/whtc.hpp"

namespace empc::cli {

namespace {

struct BenchEngineArgs {
  CommonOptions common;
  std::string cycle_file;
  double seconds = 0;  // simulate only the first this many seconds (0: all)
  std::string stepper = "cash_karp54";
  double tol = 1e-6;  // the integrator's absolute and relative tolerance
};

// The model's fastest and slowest eigenvalue (real parts) over the steady states of every 10th
// second's inputs (every 500th 20 ms sample) of the run.
struct Stiffness {
  double fastest = 0, slowest = -1e300;
};

Stiffness cycle_stiffness(const engine::EngineParameters& p, const engine::DriveCycle& c,
                          const engine::OpenLoopResult& r) {
  Stiffness s;
  const engine::EngineSteadyState ss(p);
  const engine::EngineModel& model = ss.model();
  for (std::size_t k = 0; k < static_cast<std::size_t>(r.samples); k += 500) {
    const grids::PlantInputs u{c.n_e_rpm[k], c.u_delta_mg[k], c.u_egr_pct[k], c.u_vgt_pct[k]};
    const engine::SteadyResult sr = ss.solve(u);
    if (!sr.converged) continue;
    const engine::Stiffness st =
        engine::stiffness(model, sr.x, {u.n_e_rpm, u.u_delta_mg, u.u_egr_pct, u.u_vgt_pct});
    s.fastest = std::min(s.fastest, st.fastest.real());
    s.slowest = std::max(s.slowest, st.slowest.real());
  }
  return s;
}

void print_bench_engine(const Output& out, const engine::OpenLoopResult& r, const Stiffness& s,
                        const std::string& bad) {
  const double mean_step = r.simulated_s / static_cast<double>(r.steps);
  const double rhs_per_s = static_cast<double>(r.rhs_evaluations) / r.simulated_s;
  out.text() << std::setprecision(4) << "open-loop WHTC: " << r.simulated_s << " s simulated in "
             << r.wall_s << " s wall: " << r.real_time_factor() << " x real time (" << r.cpu_s
             << " s CPU: " << r.cpu_real_time_factor() << " x)\n"
             << "  RHS evaluations " << r.rhs_evaluations << " (" << rhs_per_s
             << " per simulated s, " << static_cast<double>(r.rhs_evaluations) / r.samples
             << " per 20 ms sample), steps " << r.steps << ", rejected " << r.rejected_steps
             << "\n  " << (r.wall_s * 1e9 / static_cast<double>(r.rhs_evaluations))
             << " ns per RHS evaluation (including the stepper, wall clock)\n"
             << "  stiffness along the cycle: fastest eigenvalue " << s.fastest << " 1/s, slowest "
             << s.slowest << " 1/s; mean step " << mean_step * 1e3
             << " ms (|lambda| h = " << -s.fastest * mean_step
             << "; explicit RK 5(4) stability reaches about 3.3)\n"
             << "  torque vs. cycle demand (open loop): rms error " << r.torque_rms_error_Nm
             << " Nm\n"
             << "  states " << (bad.empty() ? "finite and in range" : "OUT OF RANGE: " + bad)
             << "\n";
}

nlohmann::json bench_engine_json(const BenchEngineArgs& a, const engine::OpenLoopResult& r,
                                 const Stiffness& s, const std::string& bad) {
  return {{"simulated_s", r.simulated_s},
          {"wall_s", r.wall_s},
          {"real_time_factor", r.real_time_factor()},
          {"cpu_s", r.cpu_s},
          {"cpu_real_time_factor", r.cpu_real_time_factor()},
          {"rhs_evaluations", r.rhs_evaluations},
          {"rhs_per_simulated_s", static_cast<double>(r.rhs_evaluations) / r.simulated_s},
          {"steps", r.steps},
          {"rejected_steps", r.rejected_steps},
          {"samples", r.samples},
          {"stepper", a.stepper},
          {"tolerance", a.tol},
          {"torque_rms_error_Nm", r.torque_rms_error_Nm},
          {"fastest_eigenvalue_1_s", s.fastest},
          {"slowest_eigenvalue_1_s", s.slowest},
          {"mean_step_s", r.simulated_s / static_cast<double>(r.steps)},
          {"states_in_range", bad.empty()},
          {"range_problems", bad}};
}

void run_bench_engine(const BenchEngineArgs& a) {
  const engine::EngineParameters p = load_engine(a.common);
  Output out(a.common.json);
  out.text() << "preparing the cycle (full-load curve, torque map)...\n" << std::flush;
  const engine::DriveCycle c = engine::make_whtc(p, a.cycle_file);
  check_range("--tol", a.tol, 1e-12, 1e-2);
  engine::PlantOptions po;
  po.integrator.abs = po.integrator.rel = a.tol;
  po.integrator.stepper =
      a.stepper == "cash_karp54" ? engine::StepperKind::cash_karp54 : engine::StepperKind::dopri5;
  engine::EnginePlant plant(p, po);
  const long samples = a.seconds > 0 ? std::lround(a.seconds / c.dt_s) : 0;
  const engine::OpenLoopResult r = engine::run_open_loop(plant, c, samples);
  const std::string bad = engine::check_physical(r, p);
  const Stiffness s = cycle_stiffness(p, c, r);
  print_bench_engine(out, r, s, bad);
  out.emit(bench_engine_json(a, r, s, bad));
  if (!bad.empty()) throw Exit(kExitFailure, "empc bench engine: states out of range");
}

}  // namespace

void register_bench_engine(CLI::App& bench) {
  auto a = std::make_shared<BenchEngineArgs>();
  CLI::App* sub = bench.add_subcommand(
      "engine", "The engine model on the open-loop 1800 s WHTC: real-time factor, RHS calls");
  sub->add_option("--cycle", a->cycle_file, "Normalised cycle CSV (default: the shipped WHTC)");
  sub->add_option("--seconds", a->seconds, "Simulate only the first S seconds (0 = all)");
  sub->add_option("--stepper", a->stepper, "Odeint stepper: cash_karp54 (default) or dopri5")
      ->check(CLI::IsMember({"dopri5", "cash_karp54"}));
  sub->add_option("--tol", a->tol, "Absolute and relative tolerance")->capture_default_str();
  add_common(sub, a->common);
  sub->callback([a] { run_bench_engine(*a); });
}

}  // namespace empc::cli
