#pragma once
// The options every `empc engine` command and `empc bench engine` share: the engine parameter
// file, --json, and the range check of a command-line value.
#include <string>

#include "tools/cli/app.hpp"
#include "tools/engine/engine_parameters.hpp"

namespace empc::cli {

struct CommonOptions {
  std::string engine_file;
  bool json = false;
};

void add_common(CLI::App* sub, CommonOptions& o);

// The engine parameters of --engine, or the shipped ones.
engine::EngineParameters load_engine(const CommonOptions& o);

// Out-of-range or non-finite inputs are a usage error at the command line (the plant would clamp).
void check_range(const std::string& option, double v, double lo, double hi);

}  // namespace empc::cli
