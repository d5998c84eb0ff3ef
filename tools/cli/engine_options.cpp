// The options the engine commands share: see engine_options.hpp.
#include "tools/cli/engine_options.hpp"

#include <cmath>
#include <filesystem>
#include <sstream>

#include "common/error.hpp"

namespace empc::cli {

void add_common(CLI::App* sub, CommonOptions& o) {
  sub->add_option("--engine", o.engine_file,
                  "Engine parameter file (default: the shipped data/engine/"
                  "wahlstrom_eriksson_2011.json)");
  sub->add_flag("--json", o.json, "Print one JSON object on stdout");
}

engine::EngineParameters load_engine(const CommonOptions& o) {
  return engine::load_engine_parameters(o.engine_file.empty()
                                            ? engine::default_engine_parameter_path()
                                            : std::filesystem::path(o.engine_file));
}

void check_range(const std::string& option, double v, double lo, double hi) {
  if (!std::isfinite(v) || v < lo || v > hi) {
    std::ostringstream m;
    m << "empc engine: " << option << " " << v << " is out of range: expected a finite value in ["
      << lo << ", " << hi << "]";
    throw Exit(kExitUsage, m.str());
  }
}

}  // namespace empc::cli
