// Google Benchmark of the C runtime's step.
//   BM_Synthetic/<mode>/<depth>: a synthetic 9 x 11 grid of full trees (depth as the argument),
//     float32 blob, over a fixed drive-cycle-like walk. Counters: tree levels and multiply-adds
//     per step (means).
//   With --blob FILE --grid FILE [--steps N] (before the benchmark flags): the inputs of a
//   closed-loop WHTC run (the first N samples, default 5000) for each mode, and on the same
//   steps
//     explicit/<mode>        empc_step,
//     online_blocked/<mode>  (b) the blob's own blocked QP at the nearest node, warm-started,
//     online_paper/<mode>    (a) the paper's online MPC: 50 free moves, the interpolated model
//                            condensed every step, the project's dense QP,
//                            both inside the runtime's own step (empc_step_with),
//   and at the end the ratios (a) / explicit and (b) / explicit measured in this one run.
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "common/atomic_file.hpp"
#include "empc/empc.h"
#include "explicit/blob/blob_writer.hpp"
#include "explicit/synthetic/synthetic_table.hpp"
#include "grids/grid.hpp"
#include "tools/cli/bench_runtime_online.hpp"
#include "tools/cli/bench_runtime_sequence.hpp"
#include "tools/cli/compile_options.hpp"

namespace {

using namespace empc::cli::benchrt;

const char* mode_name(int m) {
  return m == EMPC_MODE_FB ? "fb" : m == EMPC_MODE_LUT_FF ? "lut-ff" : "mpc-ff";
}

std::vector<std::uint8_t> blob_of_depth(int depth) {
  empc::expl::SyntheticTableSpec spec;
  spec.n_speed = 9;
  spec.n_fuel = 11;
  spec.depth = depth;
  spec.laws = 64;
  spec.two_variants = true;
  return empc::expl::write_blob(empc::expl::synthetic_table(spec), empc::expl::BlobScalar::Float32);
}

void BM_Synthetic(benchmark::State& state, int mode) {
  static std::map<int, std::vector<std::uint8_t>> blobs;
  const int depth = static_cast<int>(state.range(0));
  if (!blobs.count(depth)) blobs[depth] = blob_of_depth(depth);
  const std::vector<std::uint8_t>& blob = blobs[depth];
  empc_ctrl c;
  if (empc_init(&c, blob.data(), blob.size()) != EMPC_OK) {
    state.SkipWithError("blob rejected");
    return;
  }
  const InputSequence seq = synthetic_sequence(c, 4096, mode);
  start_replay(c, seq);
  empc_outputs out;
  std::size_t k = 0;
  double levels = 0, macs = 0;
  for (auto _ : state) {
    empc_step(&c, &seq.steps[k], &out);
    benchmark::DoNotOptimize(out);
    levels += out.levels;
    macs += out.macs;
    if (++k == seq.steps.size()) k = 0, start_replay(c, seq);
  }
  state.counters["levels"] = levels / static_cast<double>(state.iterations());
  state.counters["macs"] = macs / static_cast<double>(state.iterations());
}

// The closed-loop part: one recorded sequence and its per-step runtime state per mode.
struct Recorded {
  InputSequence seq;
  std::vector<RuntimeStep> steps;
};
struct Real {
  std::vector<std::uint8_t> blob;
  std::unique_ptr<empc::grids::Grid> grid;
  std::unique_ptr<OnlineSteps> online;
  std::map<int, Recorded> modes;
};
Real& real() {
  static Real r;
  return r;
}

void BM_Explicit(benchmark::State& state, int mode) {
  const Recorded& rec = real().modes.at(mode);
  empc_ctrl c;
  empc_init(&c, real().blob.data(), real().blob.size());
  start_replay(c, rec.seq);
  empc_outputs out;
  std::size_t k = 0;
  for (auto _ : state) {
    empc_step(&c, &rec.seq.steps[k], &out);
    benchmark::DoNotOptimize(out);
    if (++k == rec.seq.steps.size()) k = 0, start_replay(c, rec.seq);
  }
}

void BM_Online(benchmark::State& state, int mode, bool paper) {
  const Recorded& rec = real().modes.at(mode);
  OnlineSteps& online = *real().online;
  online.reset_warm_starts();
  std::size_t k = 0;
  long failed = 0;
  for (auto _ : state) {
    const OnlineResult r =
        paper ? online.paper_step(rec.steps[k]) : online.blocked_step(rec.steps[k]);
    benchmark::DoNotOptimize(r.du0);
    if (!r.ok) ++failed;
    if (++k == rec.steps.size()) k = 0;
  }
  state.counters["failed"] = static_cast<double>(failed);
}

// Prints as the console does and, at the end, the ratios of the online steps to explicit/.
class RatioReporter : public benchmark::ConsoleReporter {
 public:
  // colours only on a terminal
  RatioReporter() : ConsoleReporter(isatty(1) ? OO_Defaults : OO_Tabular) {}
  void ReportRuns(const std::vector<Run>& runs) override {
    for (const Run& r : runs)
      if (r.run_type == Run::RT_Iteration) time_[r.benchmark_name()] = r.GetAdjustedRealTime();
    ConsoleReporter::ReportRuns(runs);
  }
  void Finalize() override {
    ConsoleReporter::Finalize();
    for (const char* m : {"fb", "lut-ff", "mpc-ff"}) {
      const std::string e = std::string("explicit/") + m;
      if (!time_.count(e)) continue;
      for (const char* o : {"online_paper/", "online_blocked/"}) {
        const std::string k = o + std::string(m);
        if (time_.count(k))
          std::printf("ratio %-22s / %-16s = %10.1f\n", k.c_str(), e.c_str(), time_[k] / time_[e]);
      }
    }
  }

 private:
  std::map<std::string, double> time_;
};

}  // namespace

int main(int argc, char** argv) {
  std::string blob, grid;
  long steps = 5000;
  std::vector<char*> rest = {argv[0]};
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--blob") && i + 1 < argc)
      blob = argv[++i];
    else if (!std::strcmp(argv[i], "--grid") && i + 1 < argc)
      grid = argv[++i];
    else if (!std::strcmp(argv[i], "--steps") && i + 1 < argc)
      steps = std::atol(argv[++i]);
    else
      rest.push_back(argv[i]);
  }
  for (int m : {EMPC_MODE_FB, EMPC_MODE_LUT_FF, EMPC_MODE_MPC_FF})
    benchmark::RegisterBenchmark((std::string("BM_Synthetic/") + mode_name(m)).c_str(),
                                 BM_Synthetic, m)
        ->Arg(4)
        ->Arg(8)
        ->Arg(12);
  if (!blob.empty() && !grid.empty()) {
    try {
      Real& r = real();
      const std::string bytes = empc::read_file(blob);
      r.blob.assign(bytes.begin(), bytes.end());
      r.grid = std::make_unique<empc::grids::Grid>(empc::grids::load_grid(grid));
      const std::string manifest = empc::cli::manifest_path(blob);
      empc::cli::CompileSettings settings;
      if (std::filesystem::exists(manifest))
        settings = empc::cli::compile_settings_from_json(
            nlohmann::json::parse(empc::read_file(manifest)).at("design"), manifest);
      r.online =
          std::make_unique<OnlineSteps>(*r.grid, empc::cli::compile_options(settings).formulation);
      for (int m : {EMPC_MODE_FB, EMPC_MODE_LUT_FF, EMPC_MODE_MPC_FF}) {
        Recorded rec;
        rec.seq = closed_loop_sequence(*r.grid, r.blob, m, {}, steps, true);
        empc_ctrl c;
        empc_init(&c, r.blob.data(), r.blob.size());
        start_replay(c, rec.seq);
        empc_outputs out;
        for (const empc_inputs& in : rec.seq.steps) {
          RuntimeStep s;
          s.in = in;
          s.before = c;
          rec.steps.push_back(s);
          empc_step(&c, &in, &out);
        }
        // The blocked QPs of every node the run visits are condensed and factorized here, as
        // the blocked scheme does offline; done lazily, the first timed iteration would carry
        // that work and spoil the benchmark's own estimate of how many iterations to run.
        for (const RuntimeStep& s : rec.steps) (void)r.online->blocked_step(s);
        r.modes[m] = std::move(rec);
        const std::string n = mode_name(m);
        benchmark::RegisterBenchmark(("explicit/" + n).c_str(), BM_Explicit, m);
        benchmark::RegisterBenchmark(("online_blocked/" + n).c_str(), BM_Online, m, false);
        benchmark::RegisterBenchmark(("online_paper/" + n).c_str(), BM_Online, m, true);
      }
      std::fprintf(stderr, "inputs: %s\n", r.modes[EMPC_MODE_MPC_FF].seq.source.c_str());
    } catch (const std::exception& e) {
      std::fprintf(stderr, "bench_runtime: %s\n", e.what());
      return 1;
    }
  } else {
    std::fprintf(stderr,
                 "bench_runtime: no --blob FILE --grid FILE given: synthetic trees only, no "
                 "online comparison\n");
  }
  int n = static_cast<int>(rest.size());
  benchmark::Initialize(&n, rest.data());
  RatioReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  benchmark::Shutdown();
  return 0;
}
