// `empc bench runtime`: the C runtime's time per step for each mode over the inputs of a
// closed-loop WHTC run (or a synthetic walk), instructions per step from callgrind, tree levels
// and multiply-adds, and the same steps done online (issue 7):
//   (a) the paper's online MPC (50 free moves, the interpolated model condensed each step),
//   (b) the blob's own blocked QP at the nearest grid node, warm-started, without heap
//       allocation (its QP solves alone, which the goals use, and its whole step),
// with the ratios and the goals.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "common/atomic_file.hpp"
#include "common/error.hpp"
#include "common/json_read.hpp"
#include "empc/blob_format.h"
#include "empc/empc.h"
#include "explicit/blob/blob_writer.hpp"
#include "explicit/synthetic/synthetic_table.hpp"
#include "grids/grid.hpp"
#include "tools/cli/app.hpp"
#include "tools/cli/bench_memory_latency.hpp"
#include "tools/cli/bench_runtime_callgrind.hpp"
#include "tools/cli/bench_runtime_mode.hpp"
#include "tools/cli/bench_runtime_online.hpp"
#include "tools/cli/bench_runtime_replay.hpp"
#include "tools/cli/bench_runtime_sequence.hpp"
#include "tools/cli/compile_options.hpp"
#include "tools/plot/plot.hpp"

namespace empc::cli {

namespace {

using namespace benchrt;
namespace fs = std::filesystem;

struct Options {
  std::string blob_path, grid, cycle;
  bool synthetic = false;
  int depth = 10, laws = 64, lattice_laws = 0;
  std::string scalar = "float32";
  long steps = 0;            // 0: the whole cycle (closed loop) / 20000 (synthetic)
  int passes = 5;            // timed replays of the sequence
  long online_steps = 1000;  // steps timed online, in windows spread over the sequence
  int online_windows = 10;
  long callgrind_steps = 1000;  // window steps counted by callgrind (plus the heaviest steps)
  bool no_callgrind = false, no_online = false, quiet = false, json = false;
  std::string replay, measure;  // internal: the callgrind child
  std::string plot;             // PNG of the step-time distributions
  std::string save_sequences;   // internal: write each mode's sequence there (for profiling)
};

// The blob's design: the compile's manifest next to it, or the shipped defaults.
expl::FormulationOptions design_of_blob(const std::string& blob, std::string* where) {
  const std::string manifest = manifest_path(blob);
  if (!fs::exists(manifest)) {
    *where = "the shipped design (no manifest " + manifest + ")";
    return compile_options(CompileSettings{}).formulation;
  }
  const nlohmann::json m = nlohmann::json::parse(read_file(manifest), nullptr, false);
  if (m.is_discarded() || !m.is_object() || !m.contains("design"))
    throw InputError(manifest + ": key 'design': expected the compile's manifest (JSON)");
  *where = manifest;
  return compile_options(compile_settings_from_json(m["design"], manifest + " design")).formulation;
}

// The blob under test: the file given, or a synthetic table written to a temporary file (the
// callgrind child reads the blob from a file).
struct BenchBlob {
  std::vector<std::uint8_t> bytes;
  std::string path, source;
  bool temporary = false;
};

BenchBlob load_bench_blob(const Options& o) {
  BenchBlob b;
  b.path = o.blob_path;
  if (o.synthetic) {
    expl::SyntheticTableSpec spec;
    spec.n_speed = 9;
    spec.n_fuel = 11;
    spec.depth = o.depth;
    spec.laws = o.laws;
    spec.two_variants = true;
    spec.lattice_laws = o.lattice_laws;
    b.bytes = expl::write_blob(expl::synthetic_table(spec),
                               expl::parse_blob_scalar(o.scalar, "--scalar"));
    b.source = "synthetic 9 x 11 grid, full trees of depth " + std::to_string(o.depth) + ", " +
               std::to_string(o.laws) + " laws per controller, two variants, " + o.scalar +
               (o.lattice_laws > 0
                    ? ", every other leaf a lattice of " + std::to_string(o.lattice_laws) + " laws"
                    : "");
    b.path = (fs::temp_directory_path() / ("empc_bench_" + std::to_string(::getpid()) + ".blob"))
                 .string();
    write_file_atomic(b.path, {reinterpret_cast<const char*>(b.bytes.data()), b.bytes.size()});
    b.temporary = true;
  } else {
    if (o.blob_path.empty())
      throw Exit(kExitUsage, "empc bench runtime: give a blob file (with --grid) or --synthetic");
    const std::string bytes = read_file(o.blob_path);
    b.bytes.assign(bytes.begin(), bytes.end());
    b.source = o.blob_path;
  }
  return b;
}

// The grid the blob was compiled from and the online steps over it (none for --synthetic).
struct BenchGrid {
  std::unique_ptr<grids::Grid> grid;
  std::unique_ptr<OnlineSteps> online;
  std::string design_from = "none";
};

BenchGrid load_bench_grid(const Options& o, const empc_info& info) {
  BenchGrid g;
  if (o.synthetic) return g;
  g.grid = std::make_unique<grids::Grid>(grids::load_grid(o.grid));
  if (g.grid->n_e_rpm.size() != info.n_speed || g.grid->fuel_mg.size() != info.n_fuel)
    throw InputError(o.grid + ": expected the grid the blob was compiled from (" +
                     std::to_string(info.n_speed) + " x " + std::to_string(info.n_fuel) +
                     " nodes), got " + std::to_string(g.grid->n_e_rpm.size()) + " x " +
                     std::to_string(g.grid->fuel_mg.size()));
  if (!o.no_online)
    g.online = std::make_unique<OnlineSteps>(*g.grid, design_of_blob(o.blob_path, &g.design_from));
  return g;
}

// What a cache miss costs here: the scale of a cold step (levels in a row x this).
struct LoadLatency {
  double small = 0, blob = 0, large = 0;  // ns per dependent load within 16 KB, the blob, 64 MB
};

LoadLatency measure_load_latency(const Output& out, std::size_t blob_size) {
  const std::size_t kSmall = std::size_t{16} << 10, kLarge = std::size_t{64} << 20;
  LoadLatency l;
  l.small = dependent_load_ns(kSmall, 2000000);
  l.blob = dependent_load_ns(blob_size, 2000000);
  l.large = dependent_load_ns(kLarge, 500000);
  char line[300];
  std::snprintf(line, sizeof line,
                "  this machine: one dependent load %.1f ns within 16 KB, %.1f ns within the "
                "blob's size, %.1f ns within 64 MB (cache lines in random order)\n",
                l.small, l.blob, l.large);
  out.text() << line;
  return l;
}

// After the modes: where the inputs came from, the goals, and the online steps (a) could not
// build.
void print_summary(const Output& out, const std::string& seq_source, const BenchGrid& g,
                   long online_count, int windows, const nlohmann::json& goals) {
  out.text() << "  inputs: " << seq_source << "; online (a) and (b) on "
             << (g.online ? std::to_string(online_count) : "no") << " steps in " << windows
             << " windows spread over them; design of (b): " << g.design_from << "\n";
  for (const auto& goal : goals) out.text() << goal["text"].get<std::string>();
  if (g.online && g.online->build_failures() > 0)
    out.text() << "  online (a): " << g.online->build_failures()
               << " steps (over the three modes) whose interpolated model the formulation "
                  "rejected, the first: "
               << g.online->first_build_failure() << "\n";
}

void run(const Options& o) {
  if (!o.replay.empty()) {  // the callgrind child
    const std::string bytes = read_file(o.blob_path);
    replay_measured(std::vector<std::uint8_t>(bytes.begin(), bytes.end()), o.replay, o.measure);
    return;
  }
  const Output out(o.json);
  const BenchBlob blob = load_bench_blob(o);
  empc_ctrl c;
  const empc_status s = empc_init(&c, blob.bytes.data(), blob.bytes.size());
  if (s != EMPC_OK)
    throw InputError(o.blob_path + ": expected a valid controller blob: " + empc_status_name(s));
  empc_info info;
  empc_get_info(&c, &info);
  if (!o.synthetic && o.grid.empty())
    throw Exit(kExitUsage,
               "empc bench runtime: --grid GRID.json is needed for the closed-loop WHTC inputs "
               "and the online QPs (or --synthetic for a synthetic walk)");
  const BenchGrid g = load_bench_grid(o, info);
  const bool callgrind = !o.no_callgrind && valgrind_available();
  out.text() << "empc bench runtime: " << blob.source << ", " << info.total_size << " bytes, "
             << info.n_ctrl << " controllers, deepest tree " << info.max_depth << " levels";
  if (info.max_lattice_laws > 0)
    out.text() << ", lattice leaves of up to " << info.max_lattice_laws << " laws and "
               << info.max_lattice_terms << " masks per output";
  out.text() << "\n";
  if (!o.no_callgrind && !callgrind)
    out.text() << "  (valgrind not found: no instruction counts)\n";
  const LoadLatency load = measure_load_latency(out, info.total_size);

  nlohmann::json modes = nlohmann::json::array(), goals = nlohmann::json::array();
  plot::Panel dist{"time per step, sorted", "fraction of the steps [%]", "ns", {}};
  plot::Panel tail{"the slowest 1 % of the steps", "fraction of the steps [%]", "ns", {}};
  std::string seq_source;
  long online_count_all = 0;
  const StepWindows windows{o.online_steps, o.callgrind_steps, o.online_windows};
  for (const int m : {EMPC_MODE_FB, EMPC_MODE_LUT_FF, EMPC_MODE_MPC_FF}) {
    const InputSequence seq = o.synthetic ? synthetic_sequence(c, o.steps > 0 ? o.steps : 20000, m)
                                          : closed_loop_sequence(*g.grid, blob.bytes, m, o.cycle,
                                                                 o.steps, o.quiet || o.json);
    seq_source = seq.source;
    if (!o.save_sequences.empty())
      save_sequence(fs::path(o.save_sequences) / (std::string(mode_name(m)) + ".bin"), seq);
    ModeFigures f;
    f.mode = m;
    f.n = static_cast<long>(seq.steps.size());
    const Replay rep = time_replay(blob.bytes, seq, o.passes);
    measure_steps(rep, info, f);
    plot_distributions(rep, m, dist, tail);
    if (callgrind) count_instructions(blob.path, seq, rep, windows, f);
    if (g.online) {
      measure_online(*g.online, rep, windows, f);
      online_count_all = f.online_count;
    }
    print_mode(out, f, o.passes, callgrind, g.online != nullptr);
    modes.push_back(mode_json(f, o.passes));
    if (m == EMPC_MODE_MPC_FF) goals = check_goals(f);
  }
  print_summary(out, seq_source, g, online_count_all, o.online_windows, goals);
  if (!o.plot.empty()) {
    plot::lines(o.plot, "empc bench runtime: " + blob.source, {dist, tail});
    out.text() << "  wrote " << o.plot << "\n";
  }
  if (blob.temporary) fs::remove(blob.path);
  out.emit({{"blob", blob.source},
            {"bytes", info.total_size},
            {"max_depth", info.max_depth},
            {"max_lattice_laws", info.max_lattice_laws},
            {"max_lattice_terms", info.max_lattice_terms},
            {"inputs", seq_source},
            {"design", g.design_from},
            {"png", o.plot.empty() ? nlohmann::json() : nlohmann::json(o.plot)},
            {"dependent_load_ns",
             {{"16KB", load.small}, {"blob_size", load.blob}, {"64MB", load.large}}},
            {"modes", modes},
            {"goals", goals}});
}

}  // namespace

void register_bench_runtime(CLI::App& bench) {
  auto o = std::make_shared<Options>();
  CLI::App* sub = bench.add_subcommand(
      "runtime",
      "The ECU runtime's time per step for each mode (FB, LUT FF + FB, FF MPC + FB) over the "
      "inputs of a closed-loop WHTC run, instructions per step (callgrind), tree levels and "
      "multiply-adds, and the same steps solved online as QPs");
  sub->add_option("blob", o->blob_path, "Controller blob (from empc compile)");
  sub->add_option("--grid", o->grid, "The grid the blob was compiled from (empc grid build)");
  sub->add_option("--cycle", o->cycle, "Cycle CSV for the closed loop (default: the shipped WHTC)");
  sub->add_flag("--synthetic", o->synthetic,
                "Bench a synthetic 9 x 11 grid of full trees on a synthetic walk (no online QPs)");
  sub->add_option("--depth", o->depth, "Tree depth of the synthetic grid")
      ->check(CLI::Range(0, 20));
  sub->add_option("--laws", o->laws, "Laws per controller of the synthetic grid")
      ->check(CLI::Range(1, 100000));
  sub->add_option("--lattice-laws", o->lattice_laws,
                  "Synthetic grid: every other leaf a lattice leaf of this many laws")
      ->check(CLI::Range(0, EMPC_MAX_LATTICE_LAWS));
  sub->add_option("--scalar", o->scalar, "Scalar type of the synthetic blob")
      ->check(CLI::IsMember({"float32", "float64"}));
  sub->add_option("--steps", o->steps,
                  "Samples per mode: the first this many of the cycle (default: all of it; "
                  "synthetic: 20000)")
      ->check(CLI::Range(10L, 10000000L));
  sub->add_option("--passes", o->passes, "Timed replays of the sequence")
      ->check(CLI::Range(1, 100));
  sub->add_option("--online-steps", o->online_steps, "Steps timed online (a) and (b) per mode")
      ->check(CLI::Range(1L, 10000000L));
  sub->add_option("--online-windows", o->online_windows,
                  "Runs of consecutive steps the online and callgrind steps are taken in")
      ->check(CLI::Range(1, 1000));
  sub->add_option("--callgrind-steps", o->callgrind_steps,
                  "Window steps counted by callgrind per mode (plus the 100 heaviest)")
      ->check(CLI::Range(1L, 100000L));
  sub->add_option("--plot", o->plot, "PNG of the sorted time per step of each mode");
  sub->add_flag("--no-callgrind", o->no_callgrind, "Do not count instructions with valgrind");
  sub->add_flag("--no-online", o->no_online, "Do not time the online QPs");
  sub->add_flag("--quiet", o->quiet, "No progress lines");
  sub->add_option("--replay", o->replay, "Internal: the callgrind child's sequence")->group("");
  sub->add_option("--measure", o->measure, "Internal: the callgrind child's steps")->group("");
  sub->add_option("--save-sequences", o->save_sequences,
                  "Write each mode's input sequence to DIR/<mode>.bin (for profiling the runtime)")
      ->group("");
  sub->add_flag("--json", o->json, "Print one JSON object on stdout");
  sub->callback([o] { run(*o); });
}

}  // namespace empc::cli
