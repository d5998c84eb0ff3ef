// `empc bench runtime`: time per step of the C runtime for each mode, tree levels and
// multiply-adds per step, and (with --callgrind) instructions per step counted by valgrind.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "common/atomic_file.hpp"
#include "common/error.hpp"
#include "empc/blob_format.h"
#include "empc/empc.h"
#include "explicit/blob_writer.hpp"
#include "explicit/synthetic_table.hpp"
#include "tools/cli/app.hpp"

namespace empc::cli {

namespace {

struct Options {
  std::string blob_path;
  bool synthetic = false;
  int depth = 10, laws = 64;
  std::string scalar = "float32";
  int steps = 20000;
  bool callgrind = false;
  std::string only_mode;  // internal: run one mode without timing (the callgrind child)
  bool json = false;
};

const char* mode_name(int m) {
  return m == EMPC_MODE_FB ? "fb" : m == EMPC_MODE_LUT_FF ? "lut-ff" : "mpc-ff";
}

// A drive-cycle-like input sequence over the blob's grid: the operating point wanders over the
// grid (and a little beyond it), the set-point is the compiled steady state x_ss(rho) with steps
// now and then, the measurement follows it with a lag and noise.
std::vector<empc_inputs> input_sequence(const empc_ctrl& c, int steps, int mode) {
  empc_info info;
  empc_get_info(&c, &info);
  std::mt19937_64 rng(42);
  std::normal_distribution<double> noise(0.0, 1.0);
  const double ds = info.speed_max - info.speed_min, df = info.fuel_max - info.fuel_min;
  double speed = info.speed_min + 0.3 * ds, fuel = info.fuel_min + 0.3 * df;
  double x[2] = {1.2, 0.25}, offset[2] = {0, 0};
  std::vector<empc_inputs> seq;
  for (int k = 0; k < steps; ++k) {
    speed = std::clamp(speed + 0.01 * ds * noise(rng), info.speed_min - 0.02 * ds,
                       info.speed_max + 0.02 * ds);
    fuel = std::clamp(fuel + 0.015 * df * noise(rng), info.fuel_min - 0.02 * df,
                      info.fuel_max + 0.02 * df);
    double x_ss[2], u_ss[2];
    empc_steady_state(&c, speed, fuel, x_ss, u_ss);
    if (k % 250 == 0) offset[0] = 0.1 * noise(rng), offset[1] = 0.02 * noise(rng);
    const double r[2] = {x_ss[0] + offset[0], x_ss[1] + offset[1]};
    for (int i = 0; i < 2; ++i) x[i] += 0.1 * (r[i] - x[i]) + (i ? 0.002 : 0.01) * noise(rng);
    seq.push_back(empc_inputs{x[0], x[1], speed, fuel, r[0], r[1], mode});
  }
  return seq;
}

struct ModeResult {
  int mode;
  double median_ns = 0, p99_ns = 0, max_ns = 0;
  double levels_mean = 0, macs_mean = 0;
  unsigned levels_max = 0, macs_max = 0;
  double instructions_mean = NAN;
};

double percentile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1))];
}

ModeResult time_mode(const std::vector<std::uint8_t>& blob, int mode, int steps) {
  empc_ctrl c;
  empc_init(&c, blob.data(), blob.size());
  const std::vector<empc_inputs> seq = input_sequence(c, steps, mode);
  ModeResult r;
  r.mode = mode;
  empc_outputs out;
  for (const empc_inputs& in : seq) empc_step(&c, &in, &out);  // warm the caches
  empc_reset(&c);
  std::vector<double> ns;
  ns.reserve(seq.size());
  for (const empc_inputs& in : seq) {
    const auto t0 = std::chrono::steady_clock::now();
    empc_step(&c, &in, &out);
    const auto t1 = std::chrono::steady_clock::now();
    ns.push_back(std::chrono::duration<double, std::nano>(t1 - t0).count());
    r.levels_mean += out.levels;
    r.macs_mean += out.macs;
    r.levels_max = std::max(r.levels_max, out.levels);
    r.macs_max = std::max(r.macs_max, out.macs);
  }
  r.levels_mean /= static_cast<double>(seq.size());
  r.macs_mean /= static_cast<double>(seq.size());
  r.median_ns = percentile(ns, 0.5);
  r.p99_ns = percentile(ns, 0.99);
  r.max_ns = *std::max_element(ns.begin(), ns.end());
  return r;
}

// The callgrind child: the same steps without clocks; valgrind counts inside empc_step only.
void run_untimed(const std::vector<std::uint8_t>& blob, int mode, int steps) {
  empc_ctrl c;
  empc_init(&c, blob.data(), blob.size());
  const std::vector<empc_inputs> seq = input_sequence(c, steps, mode);
  empc_outputs out;
  for (const empc_inputs& in : seq) empc_step(&c, &in, &out);
}

// Instructions per step: runs this program under callgrind with collection only inside
// empc_step and divides the total by the number of steps.
double callgrind_instructions(const std::string& blob_path, int mode, int steps) {
  const auto out = std::filesystem::temp_directory_path() /
                   ("empc_callgrind_" + std::to_string(::getpid()) + "_" + mode_name(mode));
  const std::string self = std::filesystem::read_symlink("/proc/self/exe").string();
  const std::string cmd =
      "valgrind --tool=callgrind --toggle-collect=empc_step --callgrind-out-file=" + out.string() +
      " '" + self + "' bench runtime '" + blob_path + "' --only-mode " + mode_name(mode) +
      " --steps " + std::to_string(steps) + " >/dev/null 2>&1";
  if (std::system(cmd.c_str()) != 0)
    throw Exit(kExitFailure, "valgrind --tool=callgrind failed: " + cmd);
  std::ifstream in(out);
  std::string line;
  double total = NAN;
  while (std::getline(in, line)) {
    if (line.rfind("totals:", 0) == 0 || line.rfind("summary:", 0) == 0)
      total = std::stod(line.substr(line.find(':') + 1));
  }
  std::filesystem::remove(out);
  return total / steps;
}

void run(const Options& o) {
  const Output out(o.json);
  std::vector<std::uint8_t> blob;
  std::string blob_path = o.blob_path, source;
  expl::BlobStats stats;
  if (o.synthetic) {
    expl::SyntheticTableSpec spec;
    spec.n_speed = 9;
    spec.n_fuel = 11;
    spec.depth = o.depth;
    spec.laws = o.laws;
    spec.two_variants = true;
    blob = expl::write_blob(expl::synthetic_table(spec),
                            expl::parse_blob_scalar(o.scalar, "--scalar"), &stats);
    source = "synthetic 9 x 11 grid, full trees of depth " + std::to_string(o.depth) + ", " +
             std::to_string(o.laws) + " laws per controller, two variants, " + o.scalar;
    if (o.callgrind) {
      blob_path = (std::filesystem::temp_directory_path() /
                   ("empc_bench_" + std::to_string(::getpid()) + ".blob"))
                      .string();
      write_file_atomic(blob_path, {reinterpret_cast<const char*>(blob.data()), blob.size()});
    }
  } else {
    if (o.blob_path.empty())
      throw Exit(kExitUsage, "empc bench runtime: give a blob file or --synthetic");
    const std::string bytes = read_file(o.blob_path);
    blob.assign(bytes.begin(), bytes.end());
    source = o.blob_path;
  }
  empc_ctrl c;
  const empc_status s = empc_init(&c, blob.data(), blob.size());
  if (s != EMPC_OK) {
    throw InputError(o.blob_path + ": expected a valid controller blob: " + empc_status_name(s));
  }
  if (!o.only_mode.empty()) {
    const int m = o.only_mode == "fb"       ? EMPC_MODE_FB
                  : o.only_mode == "lut-ff" ? EMPC_MODE_LUT_FF
                                            : EMPC_MODE_MPC_FF;
    run_untimed(blob, m, o.steps);
    return;
  }
  empc_info info;
  empc_get_info(&c, &info);
  nlohmann::json modes = nlohmann::json::array();
  out.text() << "empc bench runtime: " << source << ", " << info.total_size << " bytes, "
             << info.n_ctrl << " controllers, deepest tree " << info.max_depth << " levels, "
             << o.steps << " steps per mode\n";
  for (const int m : {EMPC_MODE_FB, EMPC_MODE_LUT_FF, EMPC_MODE_MPC_FF}) {
    ModeResult r = time_mode(blob, m, o.steps);
    if (o.callgrind)
      r.instructions_mean = callgrind_instructions(blob_path, m, std::min(o.steps, 2000));
    // bound from the blob alone: four corners, each tree at its deepest
    const unsigned trees = m == EMPC_MODE_MPC_FF ? 2 : 1;
    const unsigned macs_bound = 4 * (info.max_depth * EMPC_P_FB + 2 * EMPC_P_FB) +
                                (trees == 2 ? 4 * (info.max_depth * EMPC_P_FF + 2 * EMPC_P_FF) : 0);
    char line[400];
    std::snprintf(
        line, sizeof line,
        "  %-7s median %7.0f ns  p99 %7.0f ns  max %8.0f ns  levels %5.1f (max %u, bound %u)"
        "  multiply-adds %6.1f (max %u, bound %u)",
        mode_name(m), r.median_ns, r.p99_ns, r.max_ns, r.levels_mean, r.levels_max,
        4 * trees * info.max_depth, r.macs_mean, r.macs_max, macs_bound);
    out.text() << line;
    if (o.callgrind) out.text() << "  instructions " << r.instructions_mean;
    out.text() << "\n";
    nlohmann::json j = {
        {"mode", mode_name(m)},
        {"median_ns", r.median_ns},
        {"p99_ns", r.p99_ns},
        {"max_ns", r.max_ns},
        {"levels_mean", r.levels_mean},
        {"levels_max", r.levels_max},
        {"levels_bound", 4 * trees * info.max_depth},
        {"macs_mean", r.macs_mean},
        {"macs_max", r.macs_max},
        {"macs_bound", macs_bound},
        {"instructions_mean", o.callgrind ? nlohmann::json(r.instructions_mean) : nlohmann::json()},
        {"instructions_max", nullptr},
        {"online_median_ns", nullptr},
        {"online_blocked_median_ns", nullptr}};
    modes.push_back(j);
  }
  out.text()
      << "  (online QP comparisons: not measured here yet, they need explicit/'s online MPC)\n";
  if (o.synthetic && o.callgrind) std::filesystem::remove(blob_path);
  out.emit({{"blob", source},
            {"bytes", info.total_size},
            {"max_depth", info.max_depth},
            {"steps", o.steps},
            {"modes", modes}});
}

}  // namespace

void register_bench_runtime(CLI::App& bench) {
  auto o = std::make_shared<Options>();
  CLI::App* sub = bench.add_subcommand(
      "runtime",
      "The ECU runtime's time per step for each mode (FB, LUT FF + FB, FF MPC + FB), tree levels "
      "and multiply-adds per step, instructions per step with --callgrind");
  sub->add_option("blob", o->blob_path, "Controller blob (from empc compile)");
  sub->add_flag("--synthetic", o->synthetic,
                "Bench a synthetic 9 x 11 grid of full trees instead of a blob file");
  sub->add_option("--depth", o->depth, "Tree depth of the synthetic grid")
      ->check(CLI::Range(0, 20));
  sub->add_option("--laws", o->laws, "Laws per controller of the synthetic grid")
      ->check(CLI::Range(1, 100000));
  sub->add_option("--scalar", o->scalar, "Scalar type of the synthetic blob")
      ->check(CLI::IsMember({"float32", "float64"}));
  sub->add_option("--steps", o->steps, "Steps per mode")->check(CLI::Range(10, 10000000));
  sub->add_flag("--callgrind", o->callgrind, "Count instructions per step with valgrind (slow)");
  sub->add_option("--only-mode", o->only_mode, "Internal: run one mode untimed (for callgrind)")
      ->check(CLI::IsMember({"fb", "lut-ff", "mpc-ff"}))
      ->group("");
  sub->add_flag("--json", o->json, "Print one JSON object on stdout");
  sub->callback([o] { run(*o); });
}

}  // namespace empc::cli
