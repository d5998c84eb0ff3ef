#include "tools/cli/app.hpp"

// The pipeline commands that later issues fill in; each moves to its own cmd_*.cpp when built.
namespace empc::cli {

void register_simulate(CLI::App& app) {
  register_pending(app, "simulate", "Closed-loop simulation of a control scheme on the engine", 8);
}
void register_study(CLI::App& app) {
  register_pending(app, "study", "The paper's comparison of the three schemes on a scenario", 8);
}

}  // namespace empc::cli
