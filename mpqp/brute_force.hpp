#pragma once
// An independent count of the critical regions of a small mpQP: every subset of at most n rows is
// a candidate active set; its critical region comes from a direct solve of the KKT conditions
// (by an SVD of the active rows, not the solver's QR route), and it counts when its Chebyshev
// radius in unit-box coordinates exceeds min_radius, decided by CGAL's exact LP. Exponential:
// small problems only. The default min_radius is the solver's (SolverOptions).
#include <Eigen/Dense>
#include <vector>

#include "mpqp/problem.hpp"
#include "mpqp/tolerances.hpp"

namespace empc::mpqp {

struct BruteForceResult {
  std::vector<std::vector<int>> active_sets;  // ascending sets, sorted lexicographically
  long candidates = 0;                        // subsets examined
  long licq_failures = 0;
};

// max_size < 0: up to n. Throws InputError when the number of candidates exceeds max_candidates.
BruteForceResult enumerate_regions(const Problem& problem, double min_radius = tol::kMinRadius,
                                   int max_size = -1, long max_candidates = 2000000);

// The same enumeration with each region's Chebyshev ball: points that do not come from the
// solver's partition, for checking a compiled controller inside every region, thin ones included
// (`empc verify`). Sets whose rows are linearly dependent are skipped: under the lexicographic
// rule the solver claims, every full-dimensional critical region has an independent optimal
// active set, and each independent set's region is enumerated (a dependent tight set's region is
// that of its independent subsets, with the same law), so every region's interior is reached.
struct BruteForceBall {
  std::vector<int> active;  // ascending rows of the problem (the first of duplicate rows)
  Eigen::VectorXd centre;   // Chebyshev centre in theta (the problem's own units)
  double radius = 0;        // Chebyshev radius in unit-box coordinates (theta scaled to [-1, 1])
};
struct BruteForceBalls {
  std::vector<BruteForceBall> regions;  // in the order of active_sets of enumerate_regions
  long candidates = 0, licq_failures = 0, exact_lps = 0;
};
// Parallel over the candidates unless threads == 1. Float LPs decide the radius when it is
// clearly above or below min_radius (1e-9 away); CGAL decides exactly in between.
BruteForceBalls enumerate_region_balls(const Problem& problem, double min_radius = tol::kMinRadius,
                                       int max_size = -1, long max_candidates = 2000000,
                                       unsigned threads = 0);

}  // namespace empc::mpqp
