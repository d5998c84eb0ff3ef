#include "tools/cli/app.hpp"

namespace empc::cli {

void register_bench(CLI::App& app) {
  CLI::App* bench =
      app.add_subcommand("bench", "Benchmarks that print figures (each accepts --json)");
  bench->require_subcommand(1);
  register_bench_mpqp(*bench);
  register_bench_engine(*bench);
  register_bench_runtime(*bench);
  register_bench_tree(*bench);
}

}  // namespace empc::cli
