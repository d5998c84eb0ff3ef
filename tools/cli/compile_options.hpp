#pragma once
// The explicit build's design options, shared by `empc compile`, `empc verify` and `empc demo`:
// the same flags mean the same controllers in every command.
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <vector>

#include "explicit/compile_grid.hpp"

namespace empc::cli {

struct CompileSettings {
  int horizon = 50;
  // The shipped design: one move block (du_0, then held) with the state limits at steps 1 and
  // 10. Measured with `empc compile --study` and on the whole grid (docs/compile.md): two or
  // more blocks give 5-40 times the regions and trees far beyond an ECU's flash.
  std::vector<int> blocks = {1};
  std::vector<int> steps = {1, 10};
  double envelope_margin = 0.25;
  double time_limit_s = 300;
  bool merge = false;  // merge same-law neighbours into convex unions before the tree
  unsigned threads = 0;
};

void add_compile_settings(CLI::App& cmd, CompileSettings& s);
// Validated (InputError naming the option): blocks >= 1 summing to at most the horizon, steps
// strictly increasing within 1..horizon.
expl::CompileOptions compile_options(const CompileSettings& s);
nlohmann::json compile_settings_json(const CompileSettings& s);
// Reads the "design" object written by compile_settings_json (InputError naming `source`).
CompileSettings compile_settings_from_json(const nlohmann::json& j, const std::string& source);

// The compile's manifest next to a blob: "<blob>.json".
std::string manifest_path(const std::string& blob);

}  // namespace empc::cli
