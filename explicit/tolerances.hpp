#pragma once
// The tolerances of the formulation, reduction and verification code of explicit/, each named
// once with the reason for its value (DAQP's include/constants.h is the model). Geometric ones are
// in box-normalized coordinates (theta scaled to [-1, 1] per parameter, rows of unit norm). The
// point-location tree's (tree*.cpp, TreeOptions), the reduction's law rule (ReduceOptions) and
// verify's options (VerifyOptions) are options with their reasons in their headers; the solver's
// are in mpqp/tolerances.hpp.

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
