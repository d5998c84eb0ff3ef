#pragma once
// An ExplicitController as JSON, exactly (doubles round-trip): the compile cache's entry format.
//   {"theta_lb": [...], "theta_ub": [...],
//    "nodes": [[b, left, right, law, a_0, ..., a_(p-1)], ...], "laws": [{"K": rows, "k": [...]}]}
// A controller with lattice leaves adds "lattices": [{"laws": [law indices], "terms": [[masks of
// output 0], ...]}] (controller_table.hpp, LatticeLeaf) and each node's lattice index after its
// law: [b, left, right, law, lattice, a_0, ...].
#include <nlohmann/json.hpp>
#include <string>

#include "explicit/controller_table.hpp"

namespace empc::expl {

nlohmann::json controller_to_json(const ExplicitController& c);
// Throws InputError naming `source` and the key on any malformed entry (shapes, indices out of
// range, non-finite numbers), so a damaged cache entry is reported, never used.
ExplicitController controller_from_json(const nlohmann::json& j, const std::string& source);

}  // namespace empc::expl
