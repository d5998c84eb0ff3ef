#include "tools/cli/app.hpp"

namespace empc::cli {

void register_bench(CLI::App& app) {
  CLI::App* bench =
      app.add_subcommand("bench", "Benchmarks that print figures (each accepts --json)");
  bench->require_subcommand(1);
  register_bench_mpqp(*bench);
  register_bench_engine(*bench);
  register_bench_runtime(*bench);
}

void register_bench_mpqp(CLI::App& bench) {
  register_pending(bench, "mpqp", "The offline mpQP solver on a generated benchmark set", 3);
}
void register_bench_engine(CLI::App& bench) {
  register_pending(bench, "engine", "The engine model's real-time factor on WHTC", 4);
}
void register_bench_runtime(CLI::App& bench) {
  register_pending(bench, "runtime", "The ECU runtime's time and instructions per step", 7);
}

}  // namespace empc::cli
