#include "tools/cli/app.hpp"

// The pipeline commands that later issues fill in; each moves to its own cmd_*.cpp when built.
namespace empc::cli {

void register_compile(CLI::App& app) {
  register_pending(app, "compile",
                   "Compile every grid point's FB and FF MPC into a controller blob", 6);
}
void register_verify(CLI::App& app) {
  register_pending(app, "verify", "Verify a controller blob against the online QP", 6);
}
void register_demo(CLI::App& app) {
  register_pending(app, "demo", "The whole pipeline: grid, compile, verify, WHTC study", 8);
}

}  // namespace empc::cli
