#include "tools/cli/app.hpp"

namespace empc::cli {

void register_bench_runtime(CLI::App& bench) {
  register_pending(bench, "runtime", "The ECU runtime's time and instructions per step", 7);
}

}  // namespace empc::cli
