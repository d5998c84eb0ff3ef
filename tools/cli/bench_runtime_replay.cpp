// The timed replays of `empc bench runtime`: see bench_runtime_replay.hpp.
#include "tools/cli/bench_runtime_replay.hpp"

#include <algorithm>
#include <cmath>

namespace empc::cli::benchrt {

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(std::lround(q * static_cast<double>(v.size() - 1)))];
}

double ns_between(std::chrono::steady_clock::time_point a,
                  std::chrono::steady_clock::time_point b) {
  return std::chrono::duration<double, std::nano>(b - a).count();
}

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

}  // namespace empc::cli::benchrt
