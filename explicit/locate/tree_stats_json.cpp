#include "explicit/locate/tree_stats_json.hpp"

namespace empc::expl {

nlohmann::json to_json(const TreeStats& stats) {
  return {{"regions", stats.regions},
          {"located_regions", stats.located_regions},
          {"unique_laws", stats.unique_laws},
          {"nodes", stats.nodes},
          {"leaves", stats.leaves},
          {"depth", stats.depth},
          {"candidate_planes", stats.candidate_planes},
          {"unresolved_leaves", stats.unresolved_leaves},
          {"truncated", stats.truncated},
          {"exact_lp_calls", stats.exact_lp_calls},
          {"lp_calls", stats.lp_calls},
          {"lattice_leaves", stats.lattice_leaves},
          {"lattice_rejected", stats.lattice_rejected},
          {"lattice_most_laws", stats.lattice_most_laws},
          {"lattice_most_terms", stats.lattice_most_terms},
          {"worst_multiply_adds", stats.worst_multiply_adds},
          {"worst_comparisons", stats.worst_comparisons},
          {"build_seconds", stats.build_seconds},
          {"bytes_float64", stats.bytes_float64},
          {"bytes_float32", stats.bytes_float32}};
}

}  // namespace empc::expl
