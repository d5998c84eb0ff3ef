#include "tools/cli/app.hpp"

namespace empc::cli {

void register_mpqp(CLI::App& app) {
  register_pending(app, "mpqp", "(mpqp commands; issue #3)", 3);
}

}  // namespace empc::cli
