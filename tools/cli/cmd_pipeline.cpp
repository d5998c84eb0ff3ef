#include "tools/cli/app.hpp"

// The pipeline commands that later issues fill in; each moves to its own cmd_*.cpp when built.
namespace empc::cli {

void register_demo(CLI::App& app) {
  register_pending(app, "demo", "The whole pipeline: grid, compile, verify, WHTC study", 8);
}

}  // namespace empc::cli
