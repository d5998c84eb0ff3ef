#pragma once
// Checks of a partition against its problem, with the online QP as the reference:
//  - coverage: sampled theta in the box; every feasible one lies in a region, infeasible ones lie
//    in none (checked on up to `infeasible_scans` of them by a full scan);
//  - optimality: the region's law equals the QP solution within `tol` (relative to max(1,|z|))
//    at every sample and at every region's Chebyshev centre (the float QP's answer, or CGAL's
//    exact one where the float one disagrees);
//  - overlaps: no two regions share interior. By default a proof from the regions' facets
//    (overlap_proof.hpp) clears every pair; the pairs it cannot clear (those holding a region with
//    an unmatched far facet) go to LPs, and all pairs do when those hold an overlap. With
//    OverlapMethod::Lp, pairwise LPs on bounding-box candidates, except pairs one of whose rows
//    leaves the other's box only a slab thinner than the LP's margin;
//  - continuity: at each facet's Chebyshev centre, the laws on both sides agree. The region on the
//    other side is found by stepping across at 1e-6, 1e-7, ... 1e-9 (unit-box coordinates) until
//    the region there also holds the facet centre, so that both laws are compared at a point both
//    regions hold; when none does, the facet has no neighbour: an uncovered sliver lies across.
// Searches for the region holding a point use a spatial index over the regions' boxes
// (region_locator.hpp), with the answers of a scan over all regions.
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "mpqp/partition.hpp"
#include "mpqp/problem.hpp"

namespace empc::mpqp {

// How the overlap check proves that no two regions share interior: by the facet-matching proof
// of overlap_proof.hpp, with LPs only on the pairs it cannot clear (Adjacency), or by an LP on
// every pair of regions whose bounding boxes meet (Lp). Both give the same figures.
enum class OverlapMethod { Adjacency, Lp };

struct CheckOptions {
  long samples = 100000;
  double tol = 1e-8;
  std::uint64_t seed = 1;
  unsigned threads = 0;
  long infeasible_scans = 2000;
  // Pairs tested by LP at most (a safety limit). With OverlapMethod::Lp the 4-block tracking MPC
  // (35 554 regions) needs 4.3e7, about 13 minutes on 2 threads (docs/mpqp_check.md).
  long max_overlap_pairs = 100000000;
  bool overlaps = true, continuity = true;
  OverlapMethod overlap_method = OverlapMethod::Adjacency;
  bool index = true;  // false: searches scan all regions (same answers, slower; for tests)
  bool overlap_prefilter = true;  // false: every candidate pair goes to an LP (for tests)
  bool progress = false;          // print each phase's time to stderr
  // A jump at a facet counts as a sliver's (not a discontinuity) when both laws are exact at this
  // distance on their own sides (unit-box coordinates): twice the solver's min_radius, so the
  // slab holds at most what the solver drops as thinner than that.
  double sliver_width = 2e-12;
};

struct CheckReport {
  long regions = 0;
  long samples = 0, infeasible = 0, uncovered = 0, covered_infeasible = 0, infeasible_scanned = 0;
  long located_by_scan = 0;        // samples whose QP active set did not name their region
  long exact_second_opinions = 0;  // points where CGAL's exact QP decided (see check.cpp)
  double max_error = 0.0;          // over samples and centres (relative, see CheckOptions::tol)
  double max_center_error = 0.0;
  long bad_centers = 0;  // centres where the law is off or the QP is infeasible
  long overlaps = 0;
  long overlap_candidate_pairs = 0;  // pairs whose bounding boxes meet
  long overlap_pairs_separated = 0;  // of those, pairs a row of one separates from the other's box
  long overlap_pairs_tested = 0;     // pairs tested by LP (the rest)
  bool overlap_check_complete = true;
  std::string overlap_method;  // "adjacency" or "lp"
  // The proof's figures (adjacency): complete, reference_region, far_facets, unmatched_far_facets,
  // unmatched_regions, containment_lps; all_pairs_tested when an overlap sent every pair to LPs.
  nlohmann::json overlap_proof = nlohmann::json::object();
  long facets_tested = 0, discontinuities = 0;
  long facets_without_neighbour = 0;  // feasible across, but no region there meets the facet
  double max_jump = 0.0;              // largest law difference at a facet point (relative)
  // ... less what the facet's misfit between the two regions explains (see check.cpp)
  double max_unexplained_jump = 0.0;  // over the discontinuities
  // Jumps at facets across which both laws are exact beyond a slab of width 2 sliver_width (a
  // sliver thinner than the solver keeps): counted apart, not failures.
  long jumps_across_slivers = 0;
  double max_sliver_jump = 0.0;
  double seconds = 0.0;
  std::vector<std::pair<std::string, double>> phase_seconds;  // wall time of each phase, in order
  // The first discontinuities found (at most 20): regions, facet row, jump, the facet point
  // theta, both regions' Chebyshev radii, Frobenius norms of K and active sets.
  std::vector<nlohmann::json> discontinuity_details;
  // The overlapping pairs (at most kMaxDetails): both regions' active sets and Chebyshev radii,
  // and the radius and centre of the largest ball they share, in theta.
  std::vector<nlohmann::json> overlap_details;
  std::vector<std::string> failures;  // human-readable, empty when everything passed
  bool ok() const { return failures.empty(); }
  nlohmann::json to_json() const;
};

CheckReport check_partition(const Partition& part, const Problem& problem,
                            const CheckOptions& options = {});

}  // namespace empc::mpqp
