#include "tools/cli/app.hpp"

namespace empc::cli {

void register_engine(CLI::App& app) {
  register_pending(app, "engine", "(engine commands; issue #4)", 4);
}

void register_bench_engine(CLI::App& bench) {
  register_pending(bench, "engine", "The engine model's real-time factor on WHTC", 4);
}

}  // namespace empc::cli
