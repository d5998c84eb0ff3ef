#pragma once
// The per-controller figures of issue 6 item 4 as JSON, for `empc compile` reports.
#include <nlohmann/json.hpp>

#include "explicit/locate/tree.hpp"

namespace empc::expl {

// {"regions", "located_regions", "unique_laws", "nodes", "leaves", "depth", "candidate_planes",
//  "unresolved_leaves", "lp_calls", "lattice_leaves", "lattice_rejected", "lattice_most_laws",
//  "lattice_most_terms", "worst_multiply_adds", "worst_comparisons", "build_seconds",
//  "bytes_float64", "bytes_float32"}
nlohmann::json to_json(const TreeStats& stats);

}  // namespace empc::expl
