#pragma once
// What the online controllers need of the grid, in the shape the explicit ones have it: a
// ControllerTable without trees (node data, tuning-variant slots and split, the compiled parameter
// boxes Theta) plus the PointModel of every (node, slot), from which the online QPs are built.
// Running TableController on this skeleton with OnlineCornerLaws (online_laws.hpp) is the
// runtime's own step (empc_step_with) with each corner's law replaced by its QP: the same
// clamping, variant choice, blend and combination, so explicit and online differ only by the laws.
//
// Slots (the blob's variant 0 and 1, docs/blob.md), node data and limits are the compiler's
// (explicit/compile_grid.hpp: variant_order, node_tables), so the skeleton equals the compiled
// table without its trees.
#include <vector>

#include "explicit/controller_table.hpp"
#include "explicit/formulate/point_from_grid.hpp"
#include "explicit/formulate/point_model.hpp"
#include "grids/grid.hpp"

namespace empc::sim {

struct OnlineGrid {
  expl::ControllerTable skeleton;  // boxes only: every ExplicitController has no nodes, no laws
  // models[node][slot]: the point model (with the grid variant's tuning) of each slot.
  std::vector<std::vector<expl::PointModel>> models;
  std::vector<std::vector<int>> grid_variant;  // the grid tuning variant each slot came from
};

OnlineGrid build_online_grid(const grids::Grid& grid, const expl::FormulationOptions& options = {});

}  // namespace empc::sim
