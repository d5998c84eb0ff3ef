#pragma once
// Slivers located exactly. A critical region thinner than the tree's side_tol (a move at its
// bound with both soft limits of one step active: unit-box Chebyshev radius 1e-8..1e-12, law
// slopes of 1e6..1e7, docs/mpqp_degeneracy.md) cannot be told apart by the tree's planes, which
// it merges within side_tol, so the tree is built without them (tree.hpp) and each is then
// patched in: every leaf whose cell holds a core point of the sliver (tree_slivers.cpp) where
// the leaf's law is wrong becomes a chain of the sliver's own rows that cut that cell, with the
// sliver's law when theta satisfies all of them and the leaf's law otherwise. A point of the sliver
// thus gets the sliver's law, a point outside gets what the tree gave it before, to the rounding of
// the sliver's rows. The blob format is unchanged: the chain is ordinary split nodes and leaves.
#include <vector>

#include "explicit/controller_table.hpp"
#include "explicit/reduce/reduce.hpp"

namespace empc::expl {

struct SliverPatch {
  int slivers = 0;         // slivers patched into at least one leaf
  int leaves_patched = 0;  // leaves replaced by a chain
  int nodes_added = 0;
};

// `slivers`: H-representations over theta and indices into controller.laws.
SliverPatch patch_slivers(ExplicitController& controller, const std::vector<LocatedRegion>& slivers,
                          double tol);

}  // namespace empc::expl
