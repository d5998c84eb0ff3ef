#pragma once
// Point location for an explicit controller: a binary search tree over the regions' hyperplanes
// (Tondel, Johansen and Bemporad 2003). Candidate hyperplanes are the regions' facets,
// normalized and deduplicated. At each node the remaining regions are those that meet the node's
// cell (the intersection of the half-spaces on the path); a node whose regions all share one
// first-move law is a leaf (regions of one law are one piece to the tree: the law is continuous
// across them). Otherwise the node splits on the candidate that scores best under
// TreeOptions::split_rule: SplitRule::Laws (the default; ParametricDAQP's rule, Arnström and
// Axehill) minimizes the distinct laws on the larger side, then the regions cut, then the larger
// side's regions; SplitRule::Regions minimizes max(regions left, regions right) + cut_weight *
// (regions left + regions right), regions cut by the plane counted on both sides: TJB's balance
// plus a penalty on duplication (ties: fewer distinct laws on the larger side).
// With TreeOptions::lattice_max_laws, a cell of a few laws becomes a lattice leaf instead
// (tree_lattice.hpp). docs/point_location.md compares the schemes (`empc bench tree`). Which side a
// region is on comes from an exact test on region ∩ cell (a small LP, skipped when the region's
// bounding box or its own facet list already decides it). Because a plane is chosen only if it
// leaves regions on both sides, it cuts the cell, so no plane repeats on a path: the depth is at
// most the number of distinct candidate planes.
//
// Correctness: every region meeting a cell (beyond TreeOptions::side_tol in box-normalized units)
// stays in that cell's set, so every theta of the box reaches a leaf whose law is the law of the
// region containing theta, up to a sliver of that width along region boundaries. Regions that
// overlap with different laws (a solver's rounding) cannot be separated where they overlap; such
// a leaf takes its most frequent law and is counted in TreeStats::unresolved_leaves.
//
// Candidate planes are first ranked by a cheap score on a sample of the regions (own facets,
// bounding boxes, and else the sides of the region's vertices found by its bounding-box LPs:
// bounding boxes alone say "crosses" for nearly every plane on the thin slanted regions of real
// partitions, which made the ranking blind)
// and only the best few are scored exactly, so a node costs O(candidates * sample) flops plus a
// few LPs per region; levels are processed with empc::parallel_for (over nodes, or over the
// regions of a node near the root).
#include <cstddef>

#include "explicit/controller_table.hpp"
#include "explicit/reduce/reduce.hpp"

namespace empc::expl {

// How a node picks its plane among the candidates (tree.cpp, score()).
enum class SplitRule {
  Regions,  // balance the regions on each side, penalize cut regions (TJB + cut_weight)
  Laws,     // fewest distinct first-move laws on the larger side (ParametricDAQP)
};

struct TreeOptions {
  SplitRule split_rule = SplitRule::Laws;
  // Box-normalized distance below which a region does not cross a plane, and below which two
  // facet planes are one. Real mpQP partitions compute a shared facet twice (once per
  // neighbour, from different active sets) with differences of 1e-9..1e-6; a tolerance below
  // that sees slivers crossing every plane near the facet and duplicates the region without end;
  // one far above it merges distinct planes and hands points a wrong law (the figures that chose
  // 1e-7: docs/point_location.md, "Tolerances").
  double side_tol = 1e-7;
  // Regions with a unit-box Chebyshev radius below this are slivers: where the tree's laws are
  // wrong inside one by more than sliver_tol (verify's error measure), the leaves are patched to
  // locate it exactly (tree_slivers.hpp; compile_explicit only, and not when merging). Thinner
  // than side_tol, a sliver's facets lie within the tolerance of its neighbours'; a few times
  // thicker, the tree's merged planes can still hand it a neighbour's law (docs/point_location.md,
  // "Tolerances").
  double sliver_radius = 1e-6;
  double sliver_tol = 1e-9;   // a tenth of verify's tolerance
  double cut_weight = 0.3;    // 0: TJB's pure balance; larger: fewer cut regions, deeper trees
  int exact_candidates = 16;  // most candidates per node scored exactly (tree.cpp: n/2, >= 4)
  int approx_sample = 256;    // regions per node used by the cheap ranking
  // Node budget (0: none). A tree that would grow beyond it stops there: every open cell becomes
  // a leaf with its most frequent law (TreeStats::truncated, unresolved_leaves count them), so a
  // design whose tree cannot fit is reported instead of built for hours.
  long max_nodes = 0;
  // Lattice leaves (tree_lattice.hpp): a cell holding 2..lattice_max_laws distinct laws (at most
  // kMaxLatticeLaws) becomes a leaf evaluating their max-min form, when the safeguard accepts
  // it. 0: none, the tree is the plain law tree.
  int lattice_max_laws = 0;
  unsigned threads = 0;  // 0: empc::default_threads()
  bool quiet = true;     // no progress lines
};

struct TreeStats {
  int regions = 0;          // regions of the partition
  int located_regions = 0;  // what the tree located: the regions, or their merged pieces
  int unique_laws = 0;      // distinct first-move laws (ExplicitController::laws)
  int nodes = 0;            // tree nodes, internal and leaves
  int leaves = 0;
  int depth = 0;              // worst case: largest number of plane tests from root to a leaf
  int candidate_planes = 0;   // distinct facet hyperplanes of the partition (bounds depth)
  int unresolved_leaves = 0;  // leaves where no plane could separate regions of different laws
  bool truncated = false;     // stopped at TreeOptions::max_nodes: nodes is a lower bound
  long lp_calls = 0;
  long exact_lp_calls = 0;  // side tests the floating-point LP could not answer, decided exactly
  int slivers = 0;          // slivers located by patches (tree_slivers.hpp)
  int sliver_nodes = 0;     // nodes the patches added (counted in nodes)
  int lattice_leaves = 0;
  int lattice_rejected = 0;    // cells whose lattice the safeguard refused (split further)
  int lattice_most_laws = 0;   // most laws in one lattice leaf
  int lattice_most_terms = 0;  // most min terms in one lattice leaf (over its outputs)
  // Static worst case of one location (location_cost()).
  long worst_multiply_adds = 0;
  long worst_comparisons = 0;
  double build_seconds = 0;
  std::size_t bytes_float64 = 0, bytes_float32 = 0;  // controller_bytes() of the result
};

struct TreeBuild {
  ExplicitController controller;
  TreeStats stats;
};

TreeBuild build_tree(const ReducedPartition& reduced, const TreeOptions& options = {});

// Reduction and tree in one call (the compiler's per-controller step), slivers patched in.
TreeBuild compile_explicit(const mpqp::Partition& partition, int nu,
                           const ReduceOptions& reduce = {}, const TreeOptions& tree = {});

// Storage of one controller as blob version 4 stores it (docs/blob.md): the box (2p scalars), the
// distinct hyperplanes the splits use ((p + 1) scalars each), the distinct laws the leaves and
// lattices name (EMPC_NU * (p + 1) scalars each), a split record of EMPC_TREE_WORDS words per
// split and the controller record; values deduplicated after rounding to the scalar type, as
// the writer does. A distinct lattice record is a header word, then a 16-bit law index per law and
// a 16-bit mask per term, rounded up to whole 32-bit words. scalar_bytes is 8 for float64, 4 for
// float32. Computed without writing the blob, so it also sizes trees no blob can hold.
std::size_t controller_bytes(const ExplicitController& controller, int scalar_bytes);

// controller_bytes() and what it counts.
struct ControllerStorage {
  std::size_t bytes = 0;
  int splits = 0, hyperplanes = 0, laws = 0;  // distinct hyperplanes and laws stored
  std::size_t lattice_bytes = 0;              // the lattice leaves' tables
};
ControllerStorage controller_storage(const ExplicitController& controller, int scalar_bytes);

// The static worst case of one location, over every leaf: levels * p multiply-adds for the
// planes, then the leaf's laws * nu * (p + 1) (a law leaf has one law); comparisons: one per
// level, and at a lattice leaf one per min and max between its terms' values.
struct LocationCost {
  int levels = 0;  // the deepest leaf
  long multiply_adds = 0, comparisons = 0;
};
LocationCost location_cost(const ExplicitController& controller);

}  // namespace empc::expl
