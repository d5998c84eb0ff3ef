#include "tools/cli/app.hpp"

namespace empc::cli {

void register_grid(CLI::App& app) {
  register_pending(app, "grid", "(grid commands; issue #5)", 5);
}

}  // namespace empc::cli
