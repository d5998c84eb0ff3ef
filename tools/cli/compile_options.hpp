#pragma once
// The explicit build's design options, shared by `empc compile`, `empc verify` and `empc demo`:
// the same flags mean the same controllers in every command.
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <vector>

#include "explicit/compile_grid.hpp"

namespace empc::cli {

struct CompileSettings {
  // Defaults: the shipped design of expl::FormulationOptions
  // (explicit/formulate/point_from_grid.hpp).
  int horizon = expl::FormulationOptions().design.N;
  std::vector<int> blocks = expl::FormulationOptions().design.blocking.lengths;
  std::vector<int> steps = expl::FormulationOptions().design.constrained_steps;
  double envelope_margin = expl::FormulationOptions().envelope_margin;
  double time_limit_s = 300;
  // Regions thinner than this (Chebyshev radius in unit-box coordinates) are left out of the
  // tree; see docs/compile.md on slivers.
  double min_radius = expl::CompileOptions().min_radius;
  bool merge = false;  // merge same-law neighbours into convex unions before the tree
  // Cells of at most this many laws become lattice leaves (TreeOptions; 0: none). 8 is the
  // smallest that keeps the shipped grid's float32 blob under 1 MB; each law more in a leaf costs
  // the step its evaluation (docs/point_location.md, "Lattice leaves": bytes against step time).
  int lattice_max_laws = 8;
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

// The compile's manifest of `blob` as JSON, checked to hold a "design" (InputError naming the
// manifest: missing, not JSON, no design).
nlohmann::json read_manifest(const std::string& blob);

// The formulation a blob was compiled with, from its manifest, so that online controllers
// compared with the blob solve the same QPs (InputError as read_manifest).
expl::FormulationOptions blob_formulation(const std::string& blob);

}  // namespace empc::cli
