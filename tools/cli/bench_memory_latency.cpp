#include "tools/cli/bench_memory_latency.hpp"

#include <algorithm>
#include <chrono>
#include <numeric>
#include <random>
#include <vector>

namespace empc::cli::benchrt {

double dependent_load_ns(std::size_t bytes, long loads) {
  constexpr std::size_t kLine = 64, kPerLine = kLine / sizeof(std::size_t);
  const std::size_t lines = std::max<std::size_t>(2, bytes / kLine);
  // One random cycle through every line: line order[i] points at line order[i + 1].
  std::vector<std::size_t> order(lines);
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::shuffle(order.begin() + 1, order.end(), std::mt19937_64(20221213));
  std::vector<std::size_t> chain(lines * kPerLine, 0);
  for (std::size_t i = 0; i < lines; ++i)
    chain[order[i] * kPerLine] = order[(i + 1) % lines] * kPerLine;
  std::size_t at = 0;
  for (std::size_t i = 0; i < lines; ++i) at = chain[at];  // the untimed lap
  const auto t0 = std::chrono::steady_clock::now();
  for (long i = 0; i < loads; ++i) at = chain[at];
  const auto t1 = std::chrono::steady_clock::now();
  // The chain's end feeds the result, so the loop cannot be dropped.
  volatile std::size_t sink = at;
  (void)sink;
  return std::chrono::duration<double, std::nano>(t1 - t0).count() / static_cast<double>(loads);
}

}  // namespace empc::cli::benchrt
