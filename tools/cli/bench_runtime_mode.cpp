// One mode's figures in `empc bench runtime`: see bench_runtime_mode.hpp.
#include "tools/cli/bench_runtime_mode.hpp"

#include <algorithm>
#include <cstdio>
#include <utility>
#include <vector>

#include "tools/cli/bench_runtime_callgrind.hpp"

namespace empc::cli::benchrt {

const char* mode_name(int m) {
  return m == EMPC_MODE_FB ? "fb" : m == EMPC_MODE_LUT_FF ? "lut-ff" : "mpc-ff";
}

nlohmann::json number_or_null(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json();
}

StaticBound static_bound(const empc_info& info, int mode) {
  StaticBound b;
  const unsigned laws = std::max(1u, info.max_lattice_laws);
  const unsigned lattice_cmp = info.max_lattice_laws > 0
                                   ? EMPC_NU * info.max_lattice_terms * (info.max_lattice_laws + 1)
                                   : 0u;
  for (const unsigned p : {unsigned{EMPC_P_FB}, unsigned{EMPC_P_FF}}) {
    if (p == EMPC_P_FF && mode != EMPC_MODE_MPC_FF) continue;
    b.levels += 4 * info.max_depth;
    b.laws += 4 * laws;
    b.macs += 4 * (info.max_depth * p + laws * EMPC_NU * p);
    b.comparisons += 4 * (info.max_depth + lattice_cmp);
  }
  return b;
}

void measure_steps(const Replay& rep, const empc_info& info, ModeFigures& f) {
  for (long k = 0; k < f.n; ++k) {
    const empc_outputs& y = rep.out[static_cast<std::size_t>(k)];
    f.levels_mean += y.levels;
    f.macs_mean += y.macs;
    f.laws_mean += y.laws;
    f.levels_max = std::max(f.levels_max, y.levels);
    f.laws_max = std::max(f.laws_max, y.laws);
    if (y.macs > f.macs_max) f.macs_max = y.macs, f.heaviest = k;
  }
  f.levels_mean /= static_cast<double>(f.n);
  f.macs_mean /= static_cast<double>(f.n);
  f.laws_mean /= static_cast<double>(f.n);
  f.median = percentile(rep.ns, 0.5);
  f.p99 = percentile(rep.ns, 0.99);
  f.max_ns = *std::max_element(rep.ns.begin(), rep.ns.end());
  f.max_best = *std::max_element(rep.best_ns.begin(), rep.best_ns.end());
  f.max_hot = *std::max_element(rep.hot_ns.begin(), rep.hot_ns.end());
  f.median_hot = percentile(rep.hot_ns, 0.5);
  f.trees = f.mode == EMPC_MODE_MPC_FF ? 2 : 1;
  f.bound = static_bound(info, f.mode);
}

void plot_distributions(const Replay& rep, int m, plot::Panel& dist, plot::Panel& tail) {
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
      top.y.push_back(sorted[static_cast<std::size_t>(f * static_cast<double>(sorted.size() - 1))]);
    }
    tail.series.push_back(top);
  }
}

// Instructions: the window steps for the mean, plus the 100 steps with the most multiply-adds
// (the deepest descents) for the maximum.
void count_instructions(const std::string& blob_path, const InputSequence& seq, const Replay& rep,
                        const StepWindows& windows, ModeFigures& f) {
  const long n = f.n;
  const std::vector<long> win = window_steps(n, windows.callgrind_steps, windows.windows);
  std::vector<long> order(static_cast<std::size_t>(n));
  for (long k = 0; k < n; ++k) order[static_cast<std::size_t>(k)] = k;
  const long top = std::min<long>(100, n);
  std::partial_sort(order.begin(), order.begin() + top, order.end(), [&](long a, long b) {
    return rep.out[static_cast<std::size_t>(a)].macs > rep.out[static_cast<std::size_t>(b)].macs;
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
    if (w < win_sorted.size() && win_sorted[w] == ins.index[q]) sum += ins.instructions[q], ++cnt;
    if (!(ins.instructions[q] <= f.ins_max))
      f.ins_max = ins.instructions[q], f.ins_max_step = ins.index[q];
  }
  f.ins_mean = cnt ? sum / static_cast<double>(cnt) : NAN;
}

void measure_online(OnlineSteps& online, const Replay& rep, const StepWindows& windows,
                    ModeFigures& f) {
  const std::vector<long> win = window_steps(f.n, windows.online_steps, windows.windows);
  const OnlineTimes t = time_online(online, rep, win);
  f.online_med = percentile(t.paper_ns, 0.5);
  f.online_solve_med = percentile(t.paper_solve_ns, 0.5);
  f.blocked_med = percentile(t.blocked_ns, 0.5);
  f.blocked_step_med = percentile(t.blocked_step_ns, 0.5);
  f.blocked_p99 = percentile(t.blocked_ns, 0.99);
  f.blocked_max = percentile(t.blocked_ns, 1.0);
  f.blocked_warm = t.blocked_warm;
  f.blocked_dense = t.blocked_dense;
  f.paper_failed = t.paper_failed;
  f.blocked_failed = t.blocked_failed;
  f.online_count = static_cast<long>(win.size());
}

void print_mode(const Output& out, const ModeFigures& f, int passes, bool callgrind, bool online) {
  char line[800];
  std::snprintf(line, sizeof line,
                "  %-7s median %6.0f ns  p99 %6.0f ns  max %7.0f ns  worst step (best of %d "
                "passes) %5.0f ns  worst step hot in cache %5.0f ns\n"
                "          levels %5.1f (max %u)  multiply-adds %6.1f (max %u)  laws %4.1f (max "
                "%u)\n"
                "          static bound (blob header): levels %u  multiply-adds %u  laws %u  "
                "comparisons %u\n",
                mode_name(f.mode), f.median, f.p99, f.max_ns, passes, f.max_best, f.max_hot,
                f.levels_mean, f.levels_max, f.macs_mean, f.macs_max, f.laws_mean, f.laws_max,
                f.bound.levels, f.bound.macs, f.bound.laws, f.bound.comparisons);
  out.text() << line;
  if (callgrind) {
    std::snprintf(line, sizeof line, "          instructions mean %.0f, max %.0f (step %ld)\n",
                  f.ins_mean, f.ins_max, f.ins_max_step);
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
                  f.online_med, f.online_solve_med, f.online_med / f.median, f.paper_failed,
                  f.online_count, f.blocked_med, f.blocked_step_med, f.blocked_med / f.max_ns,
                  f.blocked_failed, f.blocked_p99, f.blocked_max, f.blocked_warm, f.blocked_dense);
    out.text() << line;
  }
}

nlohmann::json mode_json(const ModeFigures& f, int passes) {
  return {{"mode", mode_name(f.mode)},
          {"steps", f.n},
          {"median_ns", f.median},
          {"p99_ns", f.p99},
          {"max_ns", f.max_ns},
          {"max_best_of_passes_ns", f.max_best},
          {"passes", passes},
          {"max_hot_ns", f.max_hot},
          {"median_hot_ns", f.median_hot},
          {"instructions_mean", number_or_null(f.ins_mean)},
          {"instructions_max", number_or_null(f.ins_max)},
          {"instructions_max_step", f.ins_max_step},
          {"levels_mean", f.levels_mean},
          {"levels_max", f.levels_max},
          {"levels_bound", f.bound.levels},
          {"macs_mean", f.macs_mean},
          {"macs_max", f.macs_max},
          {"macs_max_step", f.heaviest},
          {"macs_bound", f.bound.macs},
          {"laws_mean", f.laws_mean},
          {"laws_max", f.laws_max},
          {"laws_bound", f.bound.laws},
          {"comparisons_bound", f.bound.comparisons},
          {"online_median_ns", number_or_null(f.online_med)},
          {"online_solve_median_ns", number_or_null(f.online_solve_med)},
          {"online_blocked_median_ns", number_or_null(f.blocked_med)},
          {"online_blocked_step_median_ns", number_or_null(f.blocked_step_med)},
          {"online_blocked_p99_ns", number_or_null(f.blocked_p99)},
          {"online_blocked_max_ns", number_or_null(f.blocked_max)},
          {"online_blocked_warm_start_solves", f.blocked_warm},
          {"online_blocked_dense_solves", f.blocked_dense},
          {"online_steps", f.online_count},
          {"online_failed", f.paper_failed},
          {"online_blocked_failed", f.blocked_failed},
          {"online_ratio", number_or_null(f.online_med / f.median)},
          {"online_blocked_ratio", number_or_null(f.blocked_med / f.max_ns)}};
}

nlohmann::json check_goals(const ModeFigures& f) {
  nlohmann::json goals = nlohmann::json::array();
  const auto goal = [&](const std::string& what, double value, double limit, bool below) {
    const bool ok =
        std::isfinite(value) && std::isfinite(limit) && (below ? value < limit : value >= limit);
    goals.push_back({{"goal", what},
                     {"value", number_or_null(value)},
                     {"limit", number_or_null(limit)},
                     {"met", ok}});
    char g[300];
    std::snprintf(g, sizeof g, "  goal: %-68s %10.1f vs %10.1f  %s\n", what.c_str(), value, limit,
                  !std::isfinite(value) || !std::isfinite(limit) ? "not measured"
                  : ok                                           ? "met"
                                                                 : "NOT met");
    goals.back()["text"] = g;
  };
  // The worst step three ways: every timed step (OS preemption included), each step's fastest
  // pass (the blob's lines as cold as a pass over the cycle leaves them), and each step hot in the
  // cache (the step's own work).
  goal("FF MPC + FB worst step under 1 us: max_ns", f.max_ns, 1000.0, true);
  goal("FF MPC + FB worst step under 1 us: best of the passes", f.max_best, 1000.0, true);
  goal("FF MPC + FB worst step under 1 us: hot in the cache", f.max_hot, 1000.0, true);
  goal("FF MPC + FB median at least 100 x faster than (a)", f.online_med / f.median, 100.0, false);
  goal("FF MPC + FB worst step below the median of (b): max_ns", f.max_ns, f.blocked_med, true);
  goal("FF MPC + FB worst step below the median of (b): best of the passes", f.max_best,
       f.blocked_med, true);
  goal("FF MPC + FB worst step below the median of (b): hot in the cache", f.max_hot, f.blocked_med,
       true);
  return goals;
}

}  // namespace empc::cli::benchrt
