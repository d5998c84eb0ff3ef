#pragma once
// A proof that the regions of a partition do not overlap, from their facets alone (no LP per pair
// of regions). Used by the partition check (check.hpp) in place of its pairwise LPs.
//
// The condition proved (unit-box coordinates, unit rows; full-dimensional convex regions):
//  (R) a reference point x0 lies inside exactly one region, and on no facet's hyperplane;
//  (F) every "far" facet G (one whose row x0 violates: the region lies on the side of G away
//      from x0) is covered by "near" facets: G is split into disjoint convex pieces, each held by
//      another region that has the opposite row (the same hyperplane, the normal reversed), so
//      each piece lies inside that region's facet N on the hyperplane (several pieces where
//      neighbours do not meet facet to facet);
//  (D) pieces of far facets of different regions held by the same facet N come from regions that
//      share no interior (opposite rows, or an LP).
// Then no two regions share an interior point. Why: let m(x) count the regions whose interior holds
// x. On a generic segment from x0 to any point y, m changes only where the segment crosses a
// facet hyperplane H, at a point z inside every facet of H that holds it, and it changes by
// (far facets holding z) - (near facets holding z): the regions entered minus the regions left,
// since the segment crosses H once, from x0's side. By (F) and (D), each far facet holding z has a
// piece holding z inside a near facet holding z, at most one per near facet, so m never grows:
// m(y) <= m(x0) = 1 by (R). Facets on the boundary of the feasible set or of the box are near
// facets (x0 lies inside the convex set they bound), and need nothing.
//
// Far facets that fail (F) or (D) are "unmatched"; the regions owning them are returned. The same
// argument then shows that an overlap, if any, involves one of them: at the first point of the
// segment where m reaches 2, an unmatched far facet is crossed, and its region overlaps another
// one just beyond, which therefore meets that facet. The check tests by LP only those pairs: a
// region owning an unmatched far facet, and a region whose box meets the facet's box.
//
// Tolerances: rows are taken as opposite, rows as equal and a point as inside within kPlaneTol,
// two decades below the LP pass's overlap margin (1e-7): rounding of that size can only hide a
// slab of that width, which the LP pass does not count as an overlap either.
#include <Eigen/Dense>
#include <vector>

#include "mpqp/region_locator.hpp"

namespace empc::mpqp {

struct OverlapProof {
  bool complete = false;  // (R), (F) and (D) hold: no two regions overlap
  int reference = -1;     // the region holding x0 (-1: no reference point found, nothing proved)
  long far_facets = 0;
  long unmatched_far_facets = 0;  // fail (F) or (D):
  long no_opposite = 0;           // no other region has the opposite row (F)
  long not_held = 0;              // regions with the opposite row do not hold all of G (F)
  long unseparated = 0;           // (D)
  long containment_lps = 0;       // LPs of the containment tests of (F)
  std::vector<char> unmatched;    // per region: owns an unmatched far facet (all 1 without x0)
  long unmatched_regions = 0;
  // Per region owning unmatched far facets: a box holding all of them (the region's box where no
  // better one is known). An overlap, if any, is between such a region and one meeting this box.
  std::vector<Eigen::VectorXd> unmatched_lo, unmatched_hi;
};

// `boxes`: the regions' bounding boxes; `centres`: a point inside each region (its Chebyshev
// centre, unit-box coordinates).
OverlapProof prove_no_overlap(const ScaledRegions& S, const RegionBoxes& boxes,
                              const std::vector<Eigen::VectorXd>& centres, unsigned threads);

// The tolerance of the proof's comparisons (see above).
inline constexpr double kPlaneTol = 1e-9;

}  // namespace empc::mpqp
