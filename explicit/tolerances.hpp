#pragma once
// The tolerances of the formulation, reduction and verification code of explicit/, each named
// once with the reason for its value (DAQP's include/constants.h is the model). Geometric ones are
// in box-normalized coordinates (theta scaled to [-1, 1] per parameter, rows of unit norm). The
// point-location tree's side tolerance and sliver bounds (TreeOptions), the reduction's law rule
// (ReduceOptions) and verify's options (VerifyOptions) are options with their reasons in their
// headers; the solver's and the dense LP's are in mpqp/tolerances.hpp.

namespace empc::expl::tol {

// ---- Formulation (point_model.cpp, mpc_mpqp.cpp, dare.cpp) -------------------------------------

// A weight matrix is symmetric, and positive (semi)definite, to this relative to its largest
// entry: a matrix written with 17 digits passes, a sign error does not.
inline constexpr double kDefinite = 1e-12;
// A DARE gain stabilizes when the closed loop's spectral radius is below 1 - kStabilizing: a
// margin of rounding size, so an integrator left unweighted (radius exactly 1) is refused.
inline constexpr double kStabilizing = 1e-9;
// A DARE solution counts as converged when its residual (relative to max(1, |P|)) is below this,
// 1e4 times the doubling's own stopping tolerance (solve_dare's `tol`, 1e-13): the terminal
// weight is then right to far more digits than the MPC's cost resolves.
inline constexpr double kDareResidual = 1e-9;
// A divisor kept away from zero (an all-zero matrix).
inline constexpr double kTinyScale = 1e-300;

// ---- Merging same-law regions (merge_regions.cpp)
// ------------------------------------------------

// A row holds on a piece when the LP's maximum exceeds its right-hand side by at most this: the
// dense LP's own feasibility tolerance (mpqp/dense_lp.cpp, mpqp::tol::kDenseLpFeasibility).
inline constexpr double kMergeHolds = 1e-9;
// A region row shorter than this after box normalization is zero (no facet).
inline constexpr double kZeroRow = 1e-12;
// Facets are matched with their opposite by their unit rows rounded to a grid of
// 1 / kFacetKeyScale: copies of a shared facet that agree to well within 1e-8 meet in one key
// (unless an entry straddles a rounding boundary, when the match is missed).
inline constexpr double kFacetKeyScale = 1e8;

// ---- Point location (locate/tree*.cpp), in unit-box coordinates --------------------------------
// The tree's own side tolerance (TreeOptions::side_tol, 1e-7) is an option; these are fixed.

// A region row shorter than this after box normalization is zero: it says nothing about theta
// (the tree's rows; tree_cells.cpp's Chebyshev LPs use kCellZeroRow, below).
inline constexpr double kTreeZeroRow = 1e-12;
// A plane that crosses the open box by less than this (|b| >= |a|_1 - kTreeOpenBox) is a box face
// or touches only a corner: it never splits anything, so it is not a candidate.
inline constexpr double kTreeOpenBox = 1e-9;
// A region's bounding box from its LP optima is widened by this, the dense LP's feasibility
// tolerance (mpqp::tol::kDenseLpFeasibility), so it stays an outer bound.
inline constexpr double kTreeBoxPad = 1e-9;
// SplitRule::Regions: the distinct laws on the larger side enter the score with this weight, so
// they only break ties (a count of 1e5 laws weighs 0.1, less than one region).
inline constexpr double kTreeLawTieWeight = 1e-6;
// A floating-point "not this side" (tree.cpp) or "member" (tree_lattice.cpp) whose optimum lies
// within this of the threshold is confirmed by a second LP: the dictionary simplex can stop at a
// vertex on the plane that is not optimal, 1e-8 off (docs/point_location.md, "A side test that
// needed a second opinion"); the band is the side tolerance, ten times that.
inline constexpr double kConfirmBand = 1e-7;
// tree_cells.cpp: a row whose norm is below this says nothing about theta (the cell's rows are
// path planes and region rows already of unit norm, so only an exact cancellation is this short).
inline constexpr double kCellZeroRow = 1e-14;
// tree_lattice.cpp: a law k belongs to S_ij when l_k,j >= l_i,j - kLatticeOrder on region_i
// (pulled in by the band): an absolute slack in the outputs' units (% of travel), a tenth of
// verify's 1e-8, so a law included by it lowers a min term by at most that inside the region.
inline constexpr double kLatticeOrder = 1e-9;
// tree_lattice.cpp: a difference of two laws whose gradient over the unit box is below this is a
// constant (rounding of equal slopes).
inline constexpr double kLatticeFlat = 1e-12;
// tree_lattice.cpp: the overshoot LPs' bound on z (outputs' units, % of travel): wider than any
// difference of two laws' moves that matters; a term that stays this far below the region's law
// is no risk.
inline constexpr double kLatticeOvershootRange = 1e4;
// tree_slivers.cpp: a row of the sliver is kept in a leaf's chain unless it holds on all of
// cell ∩ (the other rows) by more than this: a row that nearly touches is kept, since dropping a
// row the sliver needs would hand its law to points outside it, where it is steep (a slope of 1e7
// turns 1e-10 outside into an error of 1e-3).
inline constexpr double kSliverRowMargin = 1e-12;

// ---- Synthetic partitions for tests and benchmarks (synthetic_partition.cpp)
// ----------------------

// A plane cuts a cell when the cell reaches beyond it by more than this on both sides, and a cell
// is split further only when its Chebyshev radius exceeds it: the synthetic cells stay far
// thicker than the tree's side tolerance (1e-7).
inline constexpr double kSyntheticCut = 1e-6;
// A cell row is redundant when the other rows keep it within this (the dense LP's feasibility
// tolerance).
inline constexpr double kSyntheticRedundant = 1e-9;

}  // namespace empc::expl::tol
