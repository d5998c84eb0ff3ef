#include "tools/cli/app.hpp"

namespace empc::cli {

void register_mpqp(CLI::App& app) {
  register_pending(app, "mpqp", "(mpqp commands; issue #3)", 3);
}

void register_bench_mpqp(CLI::App& bench) {
  register_pending(bench, "mpqp", "The offline mpQP solver on a generated benchmark set", 3);
}

}  // namespace empc::cli
