#pragma once
// Regions the compile leaves out of the point-location tree: those whose Chebyshev radius, in
// unit-box coordinates (theta scaled to [-1, 1] per parameter, the units `empc verify` reports),
// is below CompileOptions::min_radius. Inside such a region the tree answers with the laws of
// the leaves the region reaches; each is reported with the largest error those laws make there.
//
// The error is found exactly, not by sampling: the tree is descended with an LP per side test
// (region, the node's path half-spaces and the box), and for every leaf the region reaches, the
// difference of the leaf's law and the region's law is maximized over region ∩ leaf cell by an
// LP per output and sign. At each maximizer the error is measured as verify measures it:
// |u_leaf - u_region|_inf / max(1, |u_region|_inf).
#include <Eigen/Dense>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "explicit/controller_table.hpp"
#include "explicit/locate/tree_cells.hpp"
#include "mpqp/partition.hpp"

namespace empc::expl {

struct LeftOutRegion {
  std::vector<int> active;      // the region's active set (rows of the mpQP)
  double radius = 0;            // Chebyshev radius, unit-box coordinates
  double radius_theta = 0;      // Chebyshev radius in theta (the problem's units)
  Eigen::VectorXd centre;       // Chebyshev centre, theta
  int leaves = 0;               // leaves of the tree the region reaches
  double max_error = 0;         // largest error of the tree's laws inside the region (see above)
  Eigen::VectorXd worst_theta;  // where it is reached (empty when no leaf was reached)
};

// The error `controller` (a tree built without `region`) makes inside `region`; nu first-move
// outputs. `radius` is the region's unit-box radius (tree_cells.hpp: unit_box_radius).
LeftOutRegion left_out_error(const ExplicitController& controller, const mpqp::Region& region,
                             double radius, int nu);

// JSON of one left-out region (the compile's report and manifest, `empc verify`'s report):
// {"active", "radius", "radius_theta", "centre", "leaves", "max_error", "worst_theta"}.
nlohmann::json left_out_json(const LeftOutRegion& region);
// InputError naming `source` and the key on a malformed entry.
LeftOutRegion left_out_from_json(const nlohmann::json& j, const std::string& source);

}  // namespace empc::expl
