#pragma once
// The tolerances of the offline mpQP solver and its kernels (mpqp/), each named once with the
// reason for its value (DAQP's include/constants.h is the model). Unless a comment says
// otherwise, lengths are in unit-box coordinates (theta scaled to [-1, 1] per parameter, as the
// solver works) and rows are unit-norm, so a tolerance compares like with like in every problem.
// How the values that were changed were found, with the figures: docs/mpqp_degeneracy.md and
// CHANGELOG.md. mpqp/check.* and the redundancy tolerance (redundancy_tolerance.hpp, a function of
// the law's slope) keep their own.

#include <cstddef>

namespace empc::mpqp::tol {

// ---- Rounding of double ----------------------------------------------------------------------

// Relative size of a correction or a step below which it is rounding noise of a double
// computation (unit roundoff 1.1e-16, times the few operations that formed it).
inline constexpr double kRoundoff = 1e-15;
// A divisor kept away from zero (a scale that may be exactly 0): smaller than any scale a
// problem has, large enough that its reciprocal is finite.
inline constexpr double kTinyScale = 1e-300;

// ---- KKT system of an active set (critical_region.cpp, brute_force.cpp) -----------------------

// LICQ: rank threshold of the unit-norm active rows (relative to the largest pivot or singular
// value). Decided on the rows' own geometry, not on A_S H^-1 A_S', whose squared condition
// number rejected sets that satisfy LICQ with margin; the real problems' nearly dependent rows
// have singular values down to 1e-7, well above it.
inline constexpr double kLicqRank = 1e-10;
// A row of A K - B and its right-hand side are identically zero (the row depends on the active
// ones, right-hand side included) when both are below
//   w (kTightRowAbs + kTightRowRel (|K| + |k| + |[B_i, b_i]| / w)),   w = |A_i|:
// relative to the terms that cancel, whose rounding grows with |K| (1e-16 |A_i| |K| times the
// solve's conditioning); an absolute threshold alone kept zero rows of rounding size and cut
// regions along arbitrary hyperplanes.
inline constexpr double kTightRowAbs = 1e-10;
inline constexpr double kTightRowRel = 1e-11;
// A multiplier is identically zero (no row of its own) when its law in s is below this relative
// to the largest multiplier term: the same relative size as kTightRowRel, for the dual side.
inline constexpr double kZeroMultiplier = 1e-11;
// A coefficient of the lexicographic perturbation (eps^(i+1) per row) counts as zero below this,
// relative to the largest one (1 + max |coefficient|): far above the rounding of the derivative
// columns, which come from the same QR solves as the law.
inline constexpr double kLexZero = 1e-9;

// ---- Exploring the graph of active sets (solver.cpp) --------------------------------------------

// Smallest Chebyshev radius of a kept region (SolverOptions::min_radius, the independent count's
// and verify's enumeration): every sliver the real problems have (unit-box radius down to 5e-11)
// is kept, and a region thinner than this is below what the float LPs resolve.
inline constexpr double kMinRadius = 1e-12;

// Smallest step across a facet when the QP is asked beyond it: the steps shrink by 10 from the
// first one (kFacetStep*) down to this, so a sliver down to this width between two regions is
// found.
inline constexpr double kMinStep = 1e-9;
// First step across a facet: 1 % of the facet's Chebyshev radius, clamped to
// [kFacetStepMin, kFacetStepMax]: close enough to the facet to land in the neighbour, far enough
// that the QP and the neighbour's rows resolve which side it is on.
inline constexpr double kFacetStepFraction = 0.01;
inline constexpr double kFacetStepMin = 1e-8;
inline constexpr double kFacetStepMax = 1e-5;
// How far outside its region a facet point may be for the region to count as reaching the facet.
inline constexpr double kReach = 1e-9;
// A point satisfies a region's rows (the active set is optimal there) within this (unit rows,
// unit-box points): the rounding of evaluating the rows, well below kReach.
inline constexpr double kContains = 1e-10;
// Regions the float rows keep with a Chebyshev radius below this are decided and built again in
// exact arithmetic (exact_region.hpp): below it the float laws of nearly dependent active rows
// were measured off at the centre and the float facets jumped (docs/mpqp_degeneracy.md).
inline constexpr double kExactSliver = 1e-7;
// A QP multiplier counts as strictly positive above this, relative to 1 + the largest: the
// primal QP's feasibility tolerance (1e-9, qp_primal.hpp), so a multiplier of rounding size is
// weakly active.
inline constexpr double kStrongMultiplier = 1e-9;
// A row is tight at the QP's solution when its slack is below this times |A_i|.
inline constexpr double kTightSlack = 1e-9;
// The tight-subset search's least-squares sign test of a candidate's multipliers, relative to
// |r| = |H z + g|: loose, since it only prefilters (the region built afterwards decides).
inline constexpr double kSubsetResidual = 1e-7;
// The tight-subset search gives up beyond this many loose tight rows (2^16 subsets) or this many
// candidates per search: its column-pivoted QRs are the solver's largest cost on the tracking
// MPC (docs/mpqp_degeneracy.md), and a degenerate point that needs more is left to the QP's sets.
inline constexpr std::size_t kMaxLooseTight = 16;
inline constexpr long kMaxSubsetCandidates = 20000;
// The search's screen (subset_screen.hpp) decides a candidate without the QR only when each of its
// unit columns is at least kScreenGap from the span of the earlier ones (the condition number is
// then at most ~2^n / kScreenGap, and the residual and multipliers it computes are the QR's to
// far below the tolerance), and only when the residual and the smallest multiplier are a factor
// kScreenMargin away from the tolerance on the side they fall; otherwise the QR decides.
inline constexpr double kScreenGap = 1e-6;
inline constexpr double kScreenMargin = 2.0;
// A row of [A, -B] shorter than this is zero (a row on theta alone, or none at all).
inline constexpr double kZeroRowNorm = 1e-14;

// ---- The independent count (brute_force.cpp)
// -----------------------------------------------------

// Relative sizes, in long double (rounding ~1e-18), of a quantity that is identically zero and of
// one that is clearly not; in between, and for float radii below kUnclearRadius, the exact
// rational computation (exact_region.hpp) decides.
inline constexpr double kClearZero = 1e-15;
inline constexpr double kClearNonzero = 1e-7;
inline constexpr double kUnclearRadius = 1e-7;
// How far the float Chebyshev radius must be from min_radius to be trusted without CGAL.
inline constexpr double kFloatRadiusMargin = 1e-9;
// A Chebyshev LP row a s <= b (before normalisation) shorter than this has no direction: it is
// identically satisfied or violated, as b decides.
inline constexpr double kZeroLpRow = 1e-12;

// ---- The exact LP's certified fast path (exact_lp_certificate.cpp)
// A set whose Chebyshev radius (unit rows) is below this is left to the exact LP: too flat for
// the floating-point solve to give a point that is inside it exactly.
inline constexpr double kCertifiedMinRadius = 1e-12;
// The floating-point optimum pulled towards the centre by these fractions until it lies inside
// the rows exactly (its tight rows may round either way).
inline constexpr double kCertifiedPulls[] = {0.0, 1e-12, 1e-9, 1e-6};

// ---- LPs, rays and slices (lp.cpp, polytope.cpp, slice.cpp)
// ---------------------------------------

// A direction or a ratio-test pivot counts as zero below this, relative to its scale.
inline constexpr double kLpPivot = 1e-12;
// A Chebyshev LP's answer is taken as it is when its centre holds its radius to within this
// (unit rows): a thousand times the rounding of a slack. Beyond it the active-set steps lost
// feasibility (a nearly singular working set) and the ball is recomputed (lp.cpp).
inline constexpr double kBallHeld = 1e-12;
// The ray shooting's pivot (relative to |u|): rows nearly parallel to the ray are never hit.
inline constexpr double kRayPivot = 1e-13;
// Two hits of a ray are a tie (the first row is not known to be the one hit) within this,
// relative; the tie is then resolved by an LP.
inline constexpr double kRayTie = 1e-9;
// A facet row's projection onto the facet shorter than this is parallel to it (constant there).
inline constexpr double kParallelToFacet = 1e-12;
// A row of a 2-D slice shorter than this does not depend on the slice's axes.
inline constexpr double kSliceZeroRow = 1e-14;

// ---- Dense QPs (qp_dense.cpp, qp_primal.cpp)
// ------------------------------------------------------

// Goldfarb-Idnani: a working-set multiplier below -kDualNegative (relative to the largest) after
// a fresh equality solve is negative (the row leaves); above, rounding.
inline constexpr double kDualNegative = 1e-13;
// Goldfarb-Idnani: a dual direction's entry counts as driving its multiplier to zero above this,
// relative to the largest entry.
inline constexpr double kDualDirection = 1e-14;
// Primal QP: a row is in the span of the working set when its least-squares residual is below
// this (rows of order 1): such a row cannot block a step, only make the working set dependent.
inline constexpr double kPrimalSpan = 1e-10;
// Primal QP: a step shorter than this, relative to |z|, is stationary.
inline constexpr double kPrimalStep = 1e-13;
// Primal QP: a multiplier below -kPrimalMultiplier (relative to 1 + |g|) is negative.
inline constexpr double kPrimalMultiplier = 1e-12;
// Primal QP: a blocking row's pivot (relative to |p|).
inline constexpr double kPrimalPivot = 1e-14;
// Primal QP under Bland's rule: step lengths within this of the shortest are ties, so the
// smallest row index among the tight rows enters, not the one rounding favours.
inline constexpr double kPrimalBlandTie = 1e-12;

// ---- Problems and the DARE (problem.cpp, dare.cpp, duplicate_rows.cpp)
// ----------------------------

// H must be symmetric to this, relative to its largest entry (a file written with 16 digits
// passes; a transposition error does not).
inline constexpr double kSymmetry = 1e-10;
// The Riccati fixed point has converged when an iteration changes P by less than this, relative;
// kDareMaxIterations bounds the loop for a plant without a stabilizing solution.
inline constexpr double kDareConverged = 1e-12;
inline constexpr int kDareMaxIterations = 100000;
// Duplicate rows are looked for among the rows whose first entries (unit rows) round to the same
// multiple of 1 / kDuplicateBucket: rows within the comparison tolerance (1e-11) share a bucket
// unless an entry lies that close to a rounding boundary.
inline constexpr double kDuplicateBucket = 1e6;

// ---- The dense LP over a box (dense_lp.cpp): explicit/'s tree, lattice leaves and merging ----
// Absolute: its rows are unit-norm over a box of unit size (the tree's coordinates).

// Smallest usable pivot: a column entry below this is rounding of a zero, and a ratio through it
// would be a huge, meaningless step.
inline constexpr double kDenseLpPivot = 1e-10;
// A reduced cost above this improves the objective; below it, it is the rounding of a zero one.
inline constexpr double kDenseLpOptimality = 1e-11;
// Phase 1 ends infeasible when the artificial variable stays above this: a cell thinner than it
// in unit coordinates is empty for the tree (its side tolerance is 1e-7, a hundred times more).
inline constexpr double kDenseLpFeasibility = 1e-9;
// After this many degenerate pivots in a row, pricing switches to Bland's rule, which cannot
// cycle; Dantzig's rule before it is faster on the common non-degenerate cells.
inline constexpr int kDenseLpDegenerateRunForBland = 20;
// An optimum is checked against the rows as given (not the updated dictionary) to this: looser
// than kDenseLpFeasibility, since the point carries the rounding of every pivot.
inline constexpr double kDenseLpResultFeasibility = 1e-8;
// Ratios within this of the shortest step are ties: the largest pivot among them leaves (the
// lowest basic index under Bland's rule); a ratio below kDenseLpDegenerateStep is a degenerate
// pivot. A wider band (1e-12) doubled the whole-grid compile's tree nodes: each tie taken above
// the shortest step leaves that row slightly negative, and 5 % of the LPs then failed their check
// against the rows (2.4 % before the two-pass test, 1.4 % now); the tree answers a failure
// conservatively (an exact LP, or the box bound kept).
inline constexpr double kDenseLpRatioTie = 1e-15;
inline constexpr double kDenseLpDegenerateStep = 1e-14;
// The optimum is confirmed by the reduced costs of its basis factored afresh from the rows: one
// above this is a real improvement the updated dictionary lost (its nonbasic variables range over
// at most 2 sqrt(n) in unit coordinates, so a reduced cost below it costs under 1e-9 of value).
inline constexpr double kDenseLpConfirmedOptimality = 1e-10;
// After this many rebuilds of the dictionary without a confirmed optimum the LP fails.
inline constexpr int kDenseLpRefreshes = 3;
// A basis whose LU pivot falls below this (rows of unit norm) is singular: not a vertex.
inline constexpr double kDenseLpSingularBasis = 1e-12;

}  // namespace empc::mpqp::tol
