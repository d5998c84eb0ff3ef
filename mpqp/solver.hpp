#pragma once
// The offline mpQP solver: explores the graph of optimal active sets from a seed, one critical
// region at a time, and returns the partition of the feasible part of the parameter box.
//
// Method (combinatorial exploration with a geometric fallback): for each active set the KKT
// system gives the affine law and the region's rows; a Chebyshev LP rejects empty and
// lower-dimensional regions; redundancy removal leaves the facets. Across each facet, the
// neighbour is first guessed combinatorially (the constraint of the facet joins the active set, or
// the multiplier that reaches zero leaves it) and confirmed by testing the guess at a point just
// across the facet's Chebyshev centre; when the guess fails (LICQ violations, weakly active
// constraints, regions that do not meet facet to facet) the QP is solved at that point and its
// optimal active set is explored instead. A region whose float Chebyshev radius is below 1e-7 is
// decided and built again in exact rational arithmetic (exact_region.hpp). Work proceeds in
// batches over a frontier, in parallel.
#include <functional>

#include "mpqp/partition.hpp"
#include "mpqp/problem.hpp"
#include "mpqp/tolerances.hpp"

namespace empc::mpqp {

struct SolverOptions {
  unsigned threads = 0;                 // 0: empc::default_threads()
  double time_limit = 0.0;              // seconds; 0 = none. Stops early with complete = false.
  double min_radius = tol::kMinRadius;  // Chebyshev radius (unit-box coordinates) of a kept region
  long max_regions = 0;                 // 0 = none
  std::uint64_t seed = 12345;           // seeds of the start points and the ray shooting
  // Called between batches with (regions found, candidates left, seconds elapsed).
  std::function<void(long, long, double)> on_progress;
};

struct SolverStats {
  double seconds = 0.0;
  bool complete = true;         // false: stopped by the time or region limit
  long candidates = 0;          // active sets examined
  long lower_dimensional = 0;   // empty or thinner than min_radius
  long licq_failures = 0;       // linearly dependent active rows
  long qp_steps = 0;            // facets where the combinatorial guess failed and a QP decided
  long lps = 0, exact_lps = 0;  // redundancy LPs, and those decided by CGAL exactly
};

Partition solve_mpqp(const Problem& problem, const SolverOptions& options = {},
                     SolverStats* stats = nullptr);

}  // namespace empc::mpqp
