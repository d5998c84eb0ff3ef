#pragma once
// The critical region of one active set decided in exact rational arithmetic (CGAL::Gmpq): the
// KKT system solved exactly, the lexicographic rule of critical_region.hpp applied with exact
// zero tests, and the region's interior decided by an exact LP. For the brute-force enumeration
// (brute_force.hpp), on the sets whose floating-point answer is too close to call: slivers whose
// rows are nearly identically tight. Milliseconds per set; the doubles of the problem are taken
// as the exact data.
#include <vector>

#include "mpqp/critical_region.hpp"
#include "mpqp/problem.hpp"

namespace empc::mpqp {

enum class ExactRegionVerdict {
  Dependent,   // the active rows are linearly dependent (exactly)
  NotOptimal,  // an identically zero multiplier or slack is lexicographically negative
  Empty,       // no interior
  Interior,    // a full-dimensional region
};

struct ExactRegion {
  ExactRegionVerdict verdict = ExactRegionVerdict::Empty;
  // Bounds on the Chebyshev radius (Euclidean, in the problem's own coordinates): the exact
  // optimum t of max t s.t. a_r s + |a_r|_1 t <= b_r (a lower bound) and sqrt(p) t (an upper
  // bound), rounded to double. Zero unless Interior.
  double radius_lower = 0.0, radius_upper = 0.0;
};

// `problem` in the coordinates the radius is wanted in (the unit box for the solver's
// min_radius); `active` ascending. The perturbation b_i -> b_i + eps^(i+1) (unscaled rows: a
// positive scaling of each row's perturbation changes no sign of the rule).
// `rows` (when given, and Interior): the region's rows rounded from the exact ones, unit-norm,
// with the tags of critical_region.hpp (multiplier m + i, slack i, box 2m + q and 2m + p + q),
// and the law z = K s + k rounded: what RegionBuilder::build gives, without its rounding. Left
// empty when a row overflows.
ExactRegion exact_region(const Problem& problem, const std::vector<int>& active,
                         RegionRows* rows = nullptr);

}  // namespace empc::mpqp
