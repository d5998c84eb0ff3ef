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
#include "explicit/blob_writer.hpp"
#include "explicit/synthetic_table.hpp"
#include "grids/grid.hpp"
#include "tools/cli/app.hpp"
#include "tools/cli/bench_memory_latency.hpp"
#include "tools/cli/bench_runtime_callgrind.hpp"
#include "tools/cli/bench_runtime_online.hpp"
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
  int depth = 10, laws = 64;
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

const char* mode_name(int m) {
  return m == EMPC_MODE_FB ? "fb" : m == EMPC_MODE_LUT_FF ? "lut-ff" : "mpc-ff";
}

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(std::lround(q * static_cast<double>(v.size() - 1)))];
}

double ns_between(std::chrono::steady_clock::time_point a,
                  std::chrono::steady_clock::time_point b) {
  return std::chrono::duration<double, std::nano>(b - a).count();
}

// `count` steps in `windows` runs of consecutive steps, spread evenly over [0, n).
std::vector<long> window_steps(long n, long count, int windows) {
  std::vector<long> out;
  if (n <= 0 || count <= 0) return out;
  count = std::min(count, n);
  windows = static_cast<int>(std::clamp<long>(windows, 1, count));
  const long len = count / windows;
  for (int w = 0; w < windows; ++w) {
    const long start = windows == 1 ? 0 : w * (n - len) / (windows - 1);
    for (long k = 0; k < len; ++k) out.push_back(start + k);
  }
  return out;
}

struct Replay {
  std::vector<RuntimeStep> steps;  // inputs and the state before each step
  std::vector<empc_outputs> out;
  std::vector<double> ns;       // every pass's time of every step
  std::vector<double> best_ns;  // per step, the fastest of the passes
  std::vector<double> hot_ns;   // per step, the fastest of five runs in a row (hot cache)
};

// Replays the sequence `passes` times (after one untimed pass to warm the caches), timing each
// step; the first pass also records the state before every step for the online comparisons.
Replay time_replay(const std::vector<std::uint8_t>& blob, const InputSequence& seq, int passes) {
  empc_ctrl c;
  empc_init(&c, blob.data(), blob.size());
  Replay r;
  const std::size_t n = seq.steps.size();
  r.steps.resize(n);
  r.out.resize(n);
  r.best_ns.assign(n, INFINITY);
  r.ns.reserve(n * static_cast<std::size_t>(passes));
  start_replay(c, seq);
  for (std::size_t k = 0; k < n; ++k) {
    r.steps[k].in = seq.steps[k];
    r.steps[k].before = c;
    empc_step(&c, &seq.steps[k], &r.out[k]);
  }
  empc_outputs out;
  // Each step again from its saved state, five times in a row: the fastest is the step with the
  // blob's lines it touches in the cache (what the step costs when memory is not the limit).
  r.hot_ns.assign(n, INFINITY);
  start_replay(c, seq);
  for (std::size_t k = 0; k < n; ++k) {
    const empc_ctrl saved = c;
    for (int q = 0; q < 5; ++q) {
      empc_ctrl t = saved;
      const auto t0 = std::chrono::steady_clock::now();
      empc_step(&t, &seq.steps[k], &out);
      const auto t1 = std::chrono::steady_clock::now();
      r.hot_ns[k] = std::min(r.hot_ns[k], ns_between(t0, t1));
    }
    empc_step(&c, &seq.steps[k], &out);
  }
  for (int p = 0; p < passes; ++p) {
    start_replay(c, seq);
    for (std::size_t k = 0; k < n; ++k) {
      const auto t0 = std::chrono::steady_clock::now();
      empc_step(&c, &seq.steps[k], &out);
      const auto t1 = std::chrono::steady_clock::now();
      const double ns = ns_between(t0, t1);
      r.ns.push_back(ns);
      r.best_ns[k] = std::min(r.best_ns[k], ns);
    }
  }
  return r;
}

struct OnlineTimes {
  std::vector<double> paper_ns, paper_solve_ns, blocked_ns, blocked_step_ns;
  long paper_failed = 0, blocked_failed = 0;
  long blocked_warm = 0, blocked_dense = 0;  // (b)'s solves by route in the timed pass
};

// (a) over the steps, then (b) in a pass of its own: interleaved with (a), whose condensing
// sweeps megabytes, every (b) step would start from a cache (a) had just emptied, and (b) would be
// timed cold where the explicit step is timed over passes of its own. (b) gets what the explicit
// step gets: one untimed pass (its nodes' QPs condensed and factorized, its data in the cache),
// then the timed pass, each from reset warm starts so both see the same sequence of working sets.
OnlineTimes time_online(OnlineSteps& online, const Replay& rep, const std::vector<long>& steps) {
  OnlineTimes t;
  online.reset_warm_starts();
  for (long k : steps) {
    const RuntimeStep& s = rep.steps[static_cast<std::size_t>(k)];
    auto t0 = std::chrono::steady_clock::now();
    const OnlineResult a = online.paper_step(s);
    auto t1 = std::chrono::steady_clock::now();
    // a failed step is not timed: it did not do the step's work
    if (a.ok) {
      t.paper_ns.push_back(ns_between(t0, t1));
      t.paper_solve_ns.push_back(a.solve_ns);
    } else {
      ++t.paper_failed;
    }
  }
  for (const bool timed : {false, true}) {
    online.reset_warm_starts();
    const std::pair<long, long> before = online.blocked_routes();
    for (long k : steps) {
      // (b): its QP solves alone (the figure the goals compare with) and its whole step
      const OnlineResult b = online.blocked_step(rep.steps[static_cast<std::size_t>(k)]);
      if (!timed) continue;
      if (b.ok) {
        t.blocked_ns.push_back(b.solve_ns);
        t.blocked_step_ns.push_back(b.step_ns);
      } else {
        ++t.blocked_failed;
      }
    }
    if (timed) {
      t.blocked_warm = online.blocked_routes().first - before.first;
      t.blocked_dense = online.blocked_routes().second - before.second;
    }
  }
  return t;
}

nlohmann::json number_or_null(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json();
}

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

void run(const Options& o) {
  if (!o.replay.empty()) {  // the callgrind child
    const std::string bytes = read_file(o.blob_path);
    replay_measured(std::vector<std::uint8_t>(bytes.begin(), bytes.end()), o.replay, o.measure);
    return;
  }
  const Output out(o.json);
  std::vector<std::uint8_t> blob;
  std::string blob_path = o.blob_path, source;
  bool temp_blob = false;
  if (o.synthetic) {
    expl::SyntheticTableSpec spec;
    spec.n_speed = 9;
    spec.n_fuel = 11;
    spec.depth = o.depth;
    spec.laws = o.laws;
    spec.two_variants = true;
    blob = expl::write_blob(expl::synthetic_table(spec),
                            expl::parse_blob_scalar(o.scalar, "--scalar"));
    source = "synthetic 9 x 11 grid, full trees of depth " + std::to_string(o.depth) + ", " +
             std::to_string(o.laws) + " laws per controller, two variants, " + o.scalar;
    blob_path = (fs::temp_directory_path() / ("empc_bench_" + std::to_string(::getpid()) + ".blob"))
                    .string();
    write_file_atomic(blob_path, {reinterpret_cast<const char*>(blob.data()), blob.size()});
    temp_blob = true;
  } else {
    if (o.blob_path.empty())
      throw Exit(kExitUsage, "empc bench runtime: give a blob file (with --grid) or --synthetic");
    const std::string bytes = read_file(o.blob_path);
    blob.assign(bytes.begin(), bytes.end());
    source = o.blob_path;
  }
  empc_ctrl c;
  const empc_status s = empc_init(&c, blob.data(), blob.size());
  if (s != EMPC_OK)
    throw InputError(o.blob_path + ": expected a valid controller blob: " + empc_status_name(s));
  empc_info info;
  empc_get_info(&c, &info);
  if (!o.synthetic && o.grid.empty())
    throw Exit(kExitUsage,
               "empc bench runtime: --grid GRID.json is needed for the closed-loop WHTC inputs "
               "and the online QPs (or --synthetic for a synthetic walk)");

  std::unique_ptr<grids::Grid> grid;
  std::unique_ptr<OnlineSteps> online;
  std::string design_from = "none";
  if (!o.synthetic) {
    grid = std::make_unique<grids::Grid>(grids::load_grid(o.grid));
    if (grid->n_e_rpm.size() != info.n_speed || grid->fuel_mg.size() != info.n_fuel)
      throw InputError(o.grid + ": expected the grid the blob was compiled from (" +
                       std::to_string(info.n_speed) + " x " + std::to_string(info.n_fuel) +
                       " nodes), got " + std::to_string(grid->n_e_rpm.size()) + " x " +
                       std::to_string(grid->fuel_mg.size()));
    if (!o.no_online)
      online = std::make_unique<OnlineSteps>(*grid, design_of_blob(o.blob_path, &design_from));
  }
  const bool callgrind = !o.no_callgrind && valgrind_available();
  out.text() << "empc bench runtime: " << source << ", " << info.total_size << " bytes, "
             << info.n_ctrl << " controllers, deepest tree " << info.max_depth << " levels\n";
  if (!o.no_callgrind && !callgrind)
    out.text() << "  (valgrind not found: no instruction counts)\n";
  // What a cache miss costs here: the scale of a cold step (levels in a row x this).
  const std::size_t kSmall = std::size_t{16} << 10, kLarge = std::size_t{64} << 20;
  const double load_small = dependent_load_ns(kSmall, 2000000);
  const double load_blob = dependent_load_ns(info.total_size, 2000000);
  const double load_large = dependent_load_ns(kLarge, 500000);
  {
    char line[300];
    std::snprintf(line, sizeof line,
                  "  this machine: one dependent load %.1f ns within 16 KB, %.1f ns within the "
                  "blob's size, %.1f ns within 64 MB (cache lines in random order)\n",
                  load_small, load_blob, load_large);
    out.text() << line;
  }

  nlohmann::json modes = nlohmann::json::array(), goals = nlohmann::json::array();
  plot::Panel dist{"time per step, sorted", "fraction of the steps [%]", "ns", {}};
  plot::Panel tail{"the slowest 1 % of the steps", "fraction of the steps [%]", "ns", {}};
  std::string seq_source;
  long online_count_all = 0;
  for (const int m : {EMPC_MODE_FB, EMPC_MODE_LUT_FF, EMPC_MODE_MPC_FF}) {
    const InputSequence seq =
        o.synthetic ? synthetic_sequence(c, o.steps > 0 ? o.steps : 20000, m)
                    : closed_loop_sequence(*grid, blob, m, o.cycle, o.steps, o.quiet || o.json);
    seq_source = seq.source;
    if (!o.save_sequences.empty())
      save_sequence(fs::path(o.save_sequences) / (std::string(mode_name(m)) + ".bin"), seq);
    const long n = static_cast<long>(seq.steps.size());
    const Replay rep = time_replay(blob, seq, o.passes);
    double levels_mean = 0, macs_mean = 0;
    unsigned levels_max = 0, macs_max = 0;
    long heaviest = 0;
    for (long k = 0; k < n; ++k) {
      const empc_outputs& y = rep.out[static_cast<std::size_t>(k)];
      levels_mean += y.levels;
      macs_mean += y.macs;
      levels_max = std::max(levels_max, y.levels);
      if (y.macs > macs_max) macs_max = y.macs, heaviest = k;
    }
    levels_mean /= static_cast<double>(n);
    macs_mean /= static_cast<double>(n);
    const double median = percentile(rep.ns, 0.5), p99 = percentile(rep.ns, 0.99);
    const double max_ns = *std::max_element(rep.ns.begin(), rep.ns.end());
    const double max_best = *std::max_element(rep.best_ns.begin(), rep.best_ns.end());
    const double max_hot = *std::max_element(rep.hot_ns.begin(), rep.hot_ns.end());
    for (const auto& [v, what] : {std::pair{&rep.best_ns, "fastest of the passes"},
                                  std::pair{&rep.hot_ns, "hot in the cache"}}) {
      std::vector<double> sorted = *v;
      std::sort(sorted.begin(), sorted.end());
      plot::Series ser{std::string(mode_name(m)) + ", " + what, {}, {}, "lines"};
      for (int q = 0; q <= 1000; ++q) {
        ser.x.push_back(q / 10.0);
        ser.y.push_back(sorted[static_cast<std::size_t>(q * (sorted.size() - 1) / 1000)]);
      }
      dist.series.push_back(ser);
      plot::Series top{ser.label, {}, {}, "lines"};
      for (int q = 0; q <= 1000; ++q) {
        const double f = 0.99 + 0.01 * q / 1000.0;
        top.x.push_back(100.0 * f);
        top.y.push_back(
            sorted[static_cast<std::size_t>(f * static_cast<double>(sorted.size() - 1))]);
      }
      tail.series.push_back(top);
    }
    const double median_hot = percentile(rep.hot_ns, 0.5);

    // Instructions: the window steps for the mean, plus the 100 steps with the most
    // multiply-adds (the deepest descents) for the maximum.
    double ins_mean = NAN, ins_max = NAN;
    long ins_max_step = -1;
    if (callgrind) {
      const std::vector<long> win = window_steps(n, o.callgrind_steps, o.online_windows);
      std::vector<long> order(static_cast<std::size_t>(n));
      for (long k = 0; k < n; ++k) order[static_cast<std::size_t>(k)] = k;
      const long top = std::min<long>(100, n);
      std::partial_sort(order.begin(), order.begin() + top, order.end(), [&](long a, long b) {
        return rep.out[static_cast<std::size_t>(a)].macs >
               rep.out[static_cast<std::size_t>(b)].macs;
      });
      std::vector<long> measured = win;
      measured.insert(measured.end(), order.begin(), order.begin() + top);
      const StepInstructions ins = callgrind_steps(blob_path, seq, measured);
      double sum = 0;
      long cnt = 0;
      std::size_t w = 0;
      std::vector<long> win_sorted = win;
      std::sort(win_sorted.begin(), win_sorted.end());
      for (std::size_t q = 0; q < ins.index.size(); ++q) {
        while (w < win_sorted.size() && win_sorted[w] < ins.index[q]) ++w;
        if (w < win_sorted.size() && win_sorted[w] == ins.index[q])
          sum += ins.instructions[q], ++cnt;
        if (!(ins.instructions[q] <= ins_max))
          ins_max = ins.instructions[q], ins_max_step = ins.index[q];
      }
      ins_mean = cnt ? sum / static_cast<double>(cnt) : NAN;
    }

    double online_med = NAN, online_solve_med = NAN, blocked_med = NAN, blocked_step_med = NAN;
    double blocked_p99 = NAN, blocked_max = NAN;  // (b)'s tail: its iterations are not bounded
    long blocked_warm = 0, blocked_dense = 0;
    long paper_failed = 0, blocked_failed = 0, online_count = 0;
    if (online) {
      const std::vector<long> win = window_steps(n, o.online_steps, o.online_windows);
      const OnlineTimes t = time_online(*online, rep, win);
      online_med = percentile(t.paper_ns, 0.5);
      online_solve_med = percentile(t.paper_solve_ns, 0.5);
      blocked_med = percentile(t.blocked_ns, 0.5);
      blocked_step_med = percentile(t.blocked_step_ns, 0.5);
      blocked_p99 = percentile(t.blocked_ns, 0.99);
      blocked_max = percentile(t.blocked_ns, 1.0);
      blocked_warm = t.blocked_warm;
      blocked_dense = t.blocked_dense;
      paper_failed = t.paper_failed;
      blocked_failed = t.blocked_failed;
      online_count = static_cast<long>(win.size());
      online_count_all = online_count;
    }

    const unsigned trees = m == EMPC_MODE_MPC_FF ? 2 : 1;
    const unsigned macs_bound = 4 * (info.max_depth * EMPC_P_FB + 2 * EMPC_P_FB) +
                                (trees == 2 ? 4 * (info.max_depth * EMPC_P_FF + 2 * EMPC_P_FF) : 0);
    char line[600];
    std::snprintf(line, sizeof line,
                  "  %-7s median %6.0f ns  p99 %6.0f ns  max %7.0f ns  worst step (best of %d "
                  "passes) %5.0f ns  worst step hot in cache %5.0f ns\n"
                  "          levels %5.1f (max %u)  multiply-adds %6.1f (max %u, bound %u)\n",
                  mode_name(m), median, p99, max_ns, o.passes, max_best, max_hot, levels_mean,
                  levels_max, macs_mean, macs_max, macs_bound);
    out.text() << line;
    if (callgrind) {
      std::snprintf(line, sizeof line, "          instructions mean %.0f, max %.0f (step %ld)\n",
                    ins_mean, ins_max, ins_max_step);
      out.text() << line;
    }
    if (online) {
      std::snprintf(line, sizeof line,
                    "          online (a) N = 50 free moves, condensed each step: median %.0f ns "
                    "(QP solve alone %.0f ns), %.0f x the explicit median; %ld of %ld failed\n"
                    "          online (b) blocked QP at the nearest node, warm-started, no heap: "
                    "QP solves median %.0f ns (whole step %.0f ns), %.1f x the explicit max; "
                    "%ld failed\n"
                    "          online (b) tail: QP solves p99 %.0f ns, max %.0f ns; %ld solves "
                    "settled by the warm-start check, %ld by the dense QP\n",
                    online_med, online_solve_med, online_med / median, paper_failed, online_count,
                    blocked_med, blocked_step_med, blocked_med / max_ns, blocked_failed,
                    blocked_p99, blocked_max, blocked_warm, blocked_dense);
      out.text() << line;
    }
    modes.push_back({{"mode", mode_name(m)},
                     {"steps", n},
                     {"median_ns", median},
                     {"p99_ns", p99},
                     {"max_ns", max_ns},
                     {"max_best_of_passes_ns", max_best},
                     {"passes", o.passes},
                     {"max_hot_ns", max_hot},
                     {"median_hot_ns", median_hot},
                     {"instructions_mean", number_or_null(ins_mean)},
                     {"instructions_max", number_or_null(ins_max)},
                     {"instructions_max_step", ins_max_step},
                     {"levels_mean", levels_mean},
                     {"levels_max", levels_max},
                     {"levels_bound", 4 * trees * info.max_depth},
                     {"macs_mean", macs_mean},
                     {"macs_max", macs_max},
                     {"macs_max_step", heaviest},
                     {"macs_bound", macs_bound},
                     {"online_median_ns", number_or_null(online_med)},
                     {"online_solve_median_ns", number_or_null(online_solve_med)},
                     {"online_blocked_median_ns", number_or_null(blocked_med)},
                     {"online_blocked_step_median_ns", number_or_null(blocked_step_med)},
                     {"online_blocked_p99_ns", number_or_null(blocked_p99)},
                     {"online_blocked_max_ns", number_or_null(blocked_max)},
                     {"online_blocked_warm_start_solves", blocked_warm},
                     {"online_blocked_dense_solves", blocked_dense},
                     {"online_steps", online_count},
                     {"online_failed", paper_failed},
                     {"online_blocked_failed", blocked_failed},
                     {"online_ratio", number_or_null(online_med / median)},
                     {"online_blocked_ratio", number_or_null(blocked_med / max_ns)}});
    if (m == EMPC_MODE_MPC_FF) {
      const auto goal = [&](const std::string& what, double value, double limit, bool below) {
        const bool ok = std::isfinite(value) && std::isfinite(limit) &&
                        (below ? value < limit : value >= limit);
        goals.push_back({{"goal", what},
                         {"value", number_or_null(value)},
                         {"limit", number_or_null(limit)},
                         {"met", ok}});
        char g[300];
        std::snprintf(g, sizeof g, "  goal: %-68s %10.1f vs %10.1f  %s\n", what.c_str(), value,
                      limit,
                      !std::isfinite(value) || !std::isfinite(limit) ? "not measured"
                      : ok                                           ? "met"
                                                                     : "NOT met");
        goals.back()["text"] = g;
      };
      // The worst step three ways: every timed step (OS preemption included), each step's
      // fastest pass (the blob's lines as cold as a pass over the cycle leaves them), and each
      // step hot in the cache (the step's own work).
      goal("FF MPC + FB worst step under 1 us: max_ns", max_ns, 1000.0, true);
      goal("FF MPC + FB worst step under 1 us: best of the passes", max_best, 1000.0, true);
      goal("FF MPC + FB worst step under 1 us: hot in the cache", max_hot, 1000.0, true);
      goal("FF MPC + FB median at least 100 x faster than (a)", online_med / median, 100.0, false);
      goal("FF MPC + FB worst step below the median of (b): max_ns", max_ns, blocked_med, true);
      goal("FF MPC + FB worst step below the median of (b): best of the passes", max_best,
           blocked_med, true);
      goal("FF MPC + FB worst step below the median of (b): hot in the cache", max_hot, blocked_med,
           true);
    }
  }
  out.text() << "  inputs: " << seq_source << "; online (a) and (b) on "
             << (online ? std::to_string(online_count_all) : "no") << " steps in "
             << o.online_windows << " windows spread over them; design of (b): " << design_from
             << "\n";
  for (const auto& g : goals) out.text() << g["text"].get<std::string>();
  if (online && online->build_failures() > 0)
    out.text() << "  online (a): " << online->build_failures()
               << " steps (over the three modes) whose interpolated model the formulation "
                  "rejected, the first: "
               << online->first_build_failure() << "\n";
  if (!o.plot.empty()) {
    plot::lines(o.plot, "empc bench runtime: " + source, {dist, tail});
    out.text() << "  wrote " << o.plot << "\n";
  }
  if (temp_blob) fs::remove(blob_path);
  out.emit({{"blob", source},
            {"bytes", info.total_size},
            {"max_depth", info.max_depth},
            {"inputs", seq_source},
            {"design", design_from},
            {"png", o.plot.empty() ? nlohmann::json() : nlohmann::json(o.plot)},
            {"dependent_load_ns",
             {{"16KB", load_small}, {"blob_size", load_blob}, {"64MB", load_large}}},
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
