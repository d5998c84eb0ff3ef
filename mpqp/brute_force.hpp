#pragma once
// An independent count of the critical regions of a small mpQP: every subset of at most n rows is
// a candidate active set; its critical region comes from a direct solve of the KKT conditions
// (by an SVD of the active rows, not the solver's QR route), and it counts when its Chebyshev
// radius in unit-box coordinates exceeds min_radius, decided by CGAL's exact LP. Exponential:
// small problems only. The default min_radius is the solver's (SolverOptions).
#include <vector>

#include "mpqp/problem.hpp"

namespace empc::mpqp {

struct BruteForceResult {
  std::vector<std::vector<int>> active_sets;  // ascending sets, sorted lexicographically
  long candidates = 0;                        // subsets examined
  long licq_failures = 0;
};

// max_size < 0: up to n. Throws InputError when the number of candidates exceeds max_candidates.
BruteForceResult enumerate_regions(const Problem& problem, double min_radius = 1e-12,
                                   int max_size = -1, long max_candidates = 2000000);

}  // namespace empc::mpqp
