#include "tools/cli/bench_runtime_sequence.hpp"

#include <algorithm>
#include <cstring>
#include <random>

#include "common/atomic_file.hpp"
#include "common/error.hpp"
#include "common/progress.hpp"
#include "tools/engine/engine_plant.hpp"
#include "tools/sim/closed_loop.hpp"

namespace empc::cli::benchrt {

namespace {

// The explicit controller of tools/sim with every empc_inputs it hands the runtime recorded.
class Recorder : public sim::LoopController {
 public:
  Recorder(std::unique_ptr<sim::LoopController> inner, InputSequence& seq)
      : inner_(std::move(inner)), seq_(seq) {}
  void reset_to(const Eigen::Vector2d& u) override {
    seq_.u0[0] = u[0];
    seq_.u0[1] = u[1];
    seq_.steps.clear();
    inner_->reset_to(u);
  }
  sim::ControlOutput step(const sim::ControlInput& in, sim::Scheme scheme) override {
    seq_.steps.push_back(empc_inputs{in.x[0], in.x[1], in.speed_rpm, in.fuel_mg, in.r[0], in.r[1],
                                     static_cast<int>(scheme)});
    return inner_->step(in, scheme);
  }

 private:
  std::unique_ptr<sim::LoopController> inner_;
  InputSequence& seq_;
};

}  // namespace

InputSequence closed_loop_sequence(const grids::Grid& grid, const std::vector<std::uint8_t>& blob,
                                   int mode, const std::filesystem::path& cycle_csv, long max_steps,
                                   bool quiet) {
  const engine::EngineParameters params =
      engine::load_engine_parameters(engine::default_engine_parameter_path());
  sim::Scenario sc = sim::make_scenario("whtc", params, cycle_csv, grid.dt_s, "--cycle");
  const std::size_t full = sc.size();
  if (max_steps > 0 && static_cast<std::size_t>(max_steps) < full) {
    sc.n_e_rpm.resize(static_cast<std::size_t>(max_steps));
    sc.fuel_mg.resize(static_cast<std::size_t>(max_steps));
    if (!sc.r_offset.empty()) sc.r_offset.resize(static_cast<std::size_t>(max_steps));
  }
  InputSequence seq;
  const sim::Scheme scheme = static_cast<sim::Scheme>(mode);
  Recorder rec(sim::make_explicit_controller(blob, "blob"), seq);
  engine::EnginePlant plant(params);
  Progress progress(std::string("bench runtime: closed-loop ") +
                        (cycle_csv.empty() ? "WHTC" : cycle_csv.string()) + " " +
                        sim::scheme_name(scheme),
                    static_cast<long>(sc.duration_s()), "s simulated", quiet);
  sim::LoopOptions lo;
  lo.progress = &progress;
  sim::run_closed_loop(grid, plant, rec, scheme, sc, lo);
  progress.finish();
  char what[256];
  std::snprintf(
      what, sizeof what,
      "%s closed loop (engine model, explicit %s), samples 0..%zu of %zu (%.0f of %.0f s)",
      cycle_csv.empty() ? "WHTC" : cycle_csv.string().c_str(), sim::scheme_name(scheme), sc.size(),
      full, sc.duration_s(), sc.dt_s * static_cast<double>(full));
  seq.source = what;
  return seq;
}

InputSequence synthetic_sequence(const empc_ctrl& c, long steps, int mode) {
  empc_info info;
  empc_get_info(&c, &info);
  std::mt19937_64 rng(42);
  std::normal_distribution<double> noise(0.0, 1.0);
  const double ds = info.speed_max - info.speed_min, df = info.fuel_max - info.fuel_min;
  double speed = info.speed_min + 0.3 * ds, fuel = info.fuel_min + 0.3 * df;
  double x[2] = {1.2, 0.25}, offset[2] = {0, 0};
  InputSequence seq;
  seq.source = "synthetic walk over the grid";
  empc_steady_state(&c, speed, fuel, x, seq.u0);
  for (long k = 0; k < steps; ++k) {
    speed = std::clamp(speed + 0.01 * ds * noise(rng), info.speed_min - 0.02 * ds,
                       info.speed_max + 0.02 * ds);
    fuel = std::clamp(fuel + 0.015 * df * noise(rng), info.fuel_min - 0.02 * df,
                      info.fuel_max + 0.02 * df);
    double x_ss[2], u_ss[2];
    empc_steady_state(&c, speed, fuel, x_ss, u_ss);
    if (k % 250 == 0) offset[0] = 0.1 * noise(rng), offset[1] = 0.02 * noise(rng);
    const double r[2] = {x_ss[0] + offset[0], x_ss[1] + offset[1]};
    for (int i = 0; i < 2; ++i) x[i] += 0.1 * (r[i] - x[i]) + (i ? 0.002 : 0.01) * noise(rng);
    seq.steps.push_back(empc_inputs{x[0], x[1], speed, fuel, r[0], r[1], mode});
  }
  return seq;
}

void start_replay(empc_ctrl& c, const InputSequence& s) {
  empc_reset_to(&c, s.u0[0], s.u0[1]);
}

void save_sequence(const std::filesystem::path& path, const InputSequence& s) {
  std::string bytes(sizeof s.u0 + s.steps.size() * sizeof(empc_inputs), '\0');
  std::memcpy(bytes.data(), s.u0, sizeof s.u0);
  if (!s.steps.empty())
    std::memcpy(bytes.data() + sizeof s.u0, s.steps.data(), s.steps.size() * sizeof(empc_inputs));
  write_file_atomic(path, bytes);
}

InputSequence load_sequence(const std::filesystem::path& path) {
  const std::string bytes = read_file(path);
  if (bytes.size() < sizeof(double[2]) ||
      (bytes.size() - sizeof(double[2])) % sizeof(empc_inputs) != 0)
    throw InputError(path.string() + ": expected an input sequence written by empc bench runtime");
  InputSequence s;
  s.source = path.string();
  std::memcpy(s.u0, bytes.data(), sizeof s.u0);
  s.steps.resize((bytes.size() - sizeof s.u0) / sizeof(empc_inputs));
  if (!s.steps.empty())
    std::memcpy(s.steps.data(), bytes.data() + sizeof s.u0, s.steps.size() * sizeof(empc_inputs));
  return s;
}

}  // namespace empc::cli::benchrt
