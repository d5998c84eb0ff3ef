#pragma once
// Shared helpers of the offline solver tests: solve a problem and run every partition check on it.
#include <gtest/gtest.h>

#include "mpqp/check.hpp"
#include "mpqp/problem.hpp"
#include "mpqp/solver.hpp"

namespace empc::mpqp::test {

struct Solved {
  Partition part;
  SolverStats stats;
  CheckReport report;
};

// Solves P and checks the partition against the online QP: coverage on `samples` random
// parameters, optimality within 1e-8, no overlaps, continuity across facets.
inline Solved solve_and_check(const Problem& P, long samples, std::uint64_t seed = 7) {
  Solved s;
  s.part = solve_mpqp(P, {}, &s.stats);
  CheckOptions co;
  co.samples = samples;
  co.seed = seed;
  co.tol = 1e-8;
  s.report = check_partition(s.part, P, co);
  return s;
}

inline void expect_valid(const Solved& s, const std::string& what) {
  EXPECT_TRUE(s.stats.complete) << what;
  EXPECT_GT(s.part.regions.size(), 0u) << what;
  EXPECT_TRUE(s.report.ok()) << what << ": " << s.report.to_json().dump();
  EXPECT_EQ(s.report.uncovered, 0) << what;
  EXPECT_EQ(s.report.covered_infeasible, 0) << what;
  EXPECT_LE(s.report.max_error, 1e-8) << what;
  EXPECT_EQ(s.report.bad_centers, 0) << what;
  EXPECT_EQ(s.report.overlaps, 0) << what;
  EXPECT_TRUE(s.report.overlap_check_complete) << what;
  EXPECT_EQ(s.report.discontinuities, 0) << what;
  EXPECT_GT(s.report.facets_tested, 0) << what;
}

}  // namespace empc::mpqp::test
