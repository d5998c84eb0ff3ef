// The offline solver's partitions against the online QP (check_partition): coverage, optimality
// within 1e-8, no overlaps, continuity, on MPCs and on hand-made degenerate problems.
#include <gtest/gtest.h>

#include "degenerate_problems.hpp"
#include "mpqp/benchmarks.hpp"
#include "mpqp/check.hpp"
#include "mpqp/solver.hpp"
#include "solver_support.hpp"

using namespace empc::mpqp;
using empc::mpqp::test::degenerate_corner;
using empc::mpqp::test::expect_valid;
using empc::mpqp::test::solve_and_check;

namespace {

// Degeneracy in an MPC: the double integrator with every state row duplicated and the input
// rows repeated as scaled copies (LICQ fails wherever they are active).
Problem duplicated_double_integrator(int N) {
  const Problem D = double_integrator_mpc(N);
  Problem P = D;
  const int m = D.m();
  P.A.resize(2 * m, D.n());
  P.b.resize(2 * m);
  P.B.resize(2 * m, D.p());
  P.A << D.A, 3.0 * D.A;
  P.b << D.b, 3.0 * D.b;
  P.B << D.B, 3.0 * D.B;
  P.name = "double integrator with duplicated rows";
  return P;
}

}  // namespace

TEST(Solver, DoubleIntegratorHorizons2To8) {
  long previous = 0;
  for (int N = 2; N <= 8; ++N) {
    const auto s = solve_and_check(double_integrator_mpc(N), 4000, N);
    expect_valid(s, "double integrator N=" + std::to_string(N));
    // Longer horizons only refine the partition of this problem.
    EXPECT_GE(static_cast<long>(s.part.regions.size()), previous) << N;
    previous = static_cast<long>(s.part.regions.size());
  }
}

TEST(Solver, RandomStableSystems) {
  std::uint64_t seed = 101;
  for (int nx = 2; nx <= 3; ++nx)
    for (int nu = 1; nu <= 2; ++nu) {
      const Problem P = random_stable_mpc(nx, nu, 4, seed++);
      expect_valid(solve_and_check(P, 3000, seed), P.name);
    }
}

TEST(Solver, DegenerateCornerWithDuplicatedAndRedundantRows) {
  const Problem P = degenerate_corner();
  const auto s = solve_and_check(P, 20000);
  // Three rows meet at the corner z = (1, 1): {0,1}, {0,2}, {1,2} are all optimal active sets
  // there, with the same law z = (1, 1); the lexicographic rule keeps one of them at each point,
  // so their regions do not overlap. Everything else must hold too.
  expect_valid(s, P.name);
  EXPECT_TRUE(s.stats.complete);
  EXPECT_EQ(s.report.uncovered, 0);
  EXPECT_LE(s.report.max_error, 1e-8);
  EXPECT_EQ(s.report.bad_centers, 0);
  EXPECT_EQ(s.report.discontinuities, 0);
  // Overlapping regions (a centre inside another region) have the same law.
  for (const Region& a : s.part.regions)
    for (const Region& b : s.part.regions) {
      if (&a == &b || ((b.Ath * a.center - b.bth).array() > -1e-9).any()) continue;
      EXPECT_LE((a.K - b.K).cwiseAbs().maxCoeff() + (a.k - b.k).cwiseAbs().maxCoeff(), 1e-9);
    }
  // Regions: unconstrained, z1 = 1, z2 = 1, z1 + z2 = 2 (two ways to the corner merge into the
  // sets with the cut), -z1 = 1, -z2 = 1 and their corners: every region's law must be one of
  // the active sets the problem allows, never one with a redundant row.
  for (const Region& r : s.part.regions)
    for (int i : r.active) {
      EXPECT_NE(i, 7) << "never-active row in an active set";
      EXPECT_NE(i, 8) << "never-active row in an active set";
    }
}

TEST(Solver, DuplicatedRowsInAnMpc) {
  const Problem P = duplicated_double_integrator(4);
  const auto s = solve_and_check(P, 4000);
  expect_valid(s, P.name);
  // The same partition as without duplicates: duplicates change no law.
  const Partition plain = solve_mpqp(double_integrator_mpc(4));
  EXPECT_EQ(s.part.regions.size(), plain.regions.size());
}

TEST(Solver, SmallRateBasedTrackingMpc) {
  const Problem P = rate_tracking_mpc(1, 8);
  const auto s = solve_and_check(P, 4000);
  expect_valid(s, P.name);
  EXPECT_EQ(P.p(), 8);
}

TEST(Solver, TimeAndRegionLimitsStopEarlyAndSaySo) {
  SolverOptions opt;
  opt.max_regions = 5;
  SolverStats st;
  const Partition part = solve_mpqp(double_integrator_mpc(8), opt, &st);
  EXPECT_FALSE(st.complete);
  EXPECT_GE(part.regions.size(), 5u);
}
