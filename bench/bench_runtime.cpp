// Google Benchmark of the C runtime's step, per mode, on a synthetic 9 x 11 grid of full trees
// (depth as the benchmark argument), float32 blob, over a fixed drive-cycle-like input sequence.
// Counters: tree levels and multiply-adds per step (means).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <random>
#include <vector>

#include "empc/empc.h"
#include "explicit/blob_writer.hpp"
#include "explicit/synthetic_table.hpp"

namespace {

std::vector<std::uint8_t> blob_of_depth(int depth) {
  empc::expl::SyntheticTableSpec spec;
  spec.n_speed = 9;
  spec.n_fuel = 11;
  spec.depth = depth;
  spec.laws = 64;
  spec.two_variants = true;
  return empc::expl::write_blob(empc::expl::synthetic_table(spec), empc::expl::BlobScalar::Float32);
}

std::vector<empc_inputs> inputs(const empc_ctrl& c, int mode) {
  empc_info info;
  empc_get_info(&c, &info);
  std::mt19937_64 rng(7);
  std::normal_distribution<double> n(0, 1);
  double speed = 0.5 * (info.speed_min + info.speed_max),
         fuel = 0.5 * (info.fuel_min + info.fuel_max);
  double x[2] = {1.2, 0.25};
  std::vector<empc_inputs> seq;
  for (int k = 0; k < 4096; ++k) {
    speed = std::clamp(speed + 20 * n(rng), info.speed_min, info.speed_max);
    fuel = std::clamp(fuel + 3 * n(rng), info.fuel_min, info.fuel_max);
    double x_ss[2], u_ss[2];
    empc_steady_state(&c, speed, fuel, x_ss, u_ss);
    for (int i = 0; i < 2; ++i) x[i] += 0.1 * (x_ss[i] - x[i]) + (i ? 0.002 : 0.01) * n(rng);
    seq.push_back(empc_inputs{x[0], x[1], speed, fuel, x_ss[0], x_ss[1], mode});
  }
  return seq;
}

void BM_Step(benchmark::State& state, int mode) {
  static std::vector<std::uint8_t> blob;
  static int depth = -1;
  if (depth != state.range(0)) {
    depth = static_cast<int>(state.range(0));
    blob = blob_of_depth(depth);
  }
  empc_ctrl c;
  if (empc_init(&c, blob.data(), blob.size()) != EMPC_OK) {
    state.SkipWithError("blob rejected");
    return;
  }
  const std::vector<empc_inputs> seq = inputs(c, mode);
  empc_outputs out;
  std::size_t k = 0;
  double levels = 0, macs = 0;
  for (auto _ : state) {
    empc_step(&c, &seq[k], &out);
    benchmark::DoNotOptimize(out);
    levels += out.levels;
    macs += out.macs;
    k = (k + 1) % seq.size();
  }
  state.counters["levels"] = benchmark::Counter(levels / static_cast<double>(state.iterations()));
  state.counters["macs"] = benchmark::Counter(macs / static_cast<double>(state.iterations()));
}

}  // namespace

BENCHMARK_CAPTURE(BM_Step, fb, EMPC_MODE_FB)->Arg(4)->Arg(8)->Arg(12);
BENCHMARK_CAPTURE(BM_Step, lut_ff, EMPC_MODE_LUT_FF)->Arg(4)->Arg(8)->Arg(12);
BENCHMARK_CAPTURE(BM_Step, mpc_ff, EMPC_MODE_MPC_FF)->Arg(4)->Arg(8)->Arg(12);

BENCHMARK_MAIN();
