#include "tools/cli/app.hpp"

namespace empc::cli {

void register_engine(CLI::App& app) {
  register_pending(app, "engine", "(engine commands; issue #4)", 4);
}

}  // namespace empc::cli
