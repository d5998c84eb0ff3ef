// The solver's regions against brute-force enumeration of every candidate active set (an
// independent KKT solve and an exact LP per candidate): the same active sets, no more, no fewer.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <string>

#include "degenerate_problems.hpp"
#include "mpqp/airpath_mpc.hpp"
#include "mpqp/benchmarks.hpp"
#include "mpqp/brute_force.hpp"
#include "mpqp/critical_region.hpp"
#include "mpqp/duplicate_rows.hpp"
#include "mpqp/exact_region.hpp"
#include "mpqp/lp.hpp"
#include "mpqp/solver.hpp"

using namespace empc::mpqp;

namespace {

std::vector<std::vector<int>> solver_sets(const Problem& P) {
  SolverStats st;
  const Partition part = solve_mpqp(P, {}, &st);
  EXPECT_TRUE(st.complete);
  std::vector<std::vector<int>> sets;
  for (const Region& r : part.regions) sets.push_back(r.active);
  std::sort(sets.begin(), sets.end());
  return sets;
}

std::string show(const std::vector<int>& s) {
  std::string o = "{";
  for (int i : s) o += " " + std::to_string(i);
  return o + " }";
}

void expect_same_regions(const Problem& P) {
  const BruteForceResult bf = enumerate_regions(P);
  auto expected = bf.active_sets;
  std::sort(expected.begin(), expected.end());
  const auto sets = solver_sets(P);
  std::string missing, extra;
  for (const auto& s : expected)
    if (!std::binary_search(sets.begin(), sets.end(), s)) missing += show(s);
  for (const auto& s : sets)
    if (!std::binary_search(expected.begin(), expected.end(), s)) extra += show(s);
  EXPECT_TRUE(missing.empty() && extra.empty())
      << P.name << ": missed by the solver " << missing << "; not found by enumeration " << extra;
  EXPECT_EQ(std::adjacent_find(sets.begin(), sets.end()), sets.end())
      << P.name << ": an active set found twice";
  EXPECT_EQ(sets, expected) << P.name;
  EXPECT_GT(bf.candidates, static_cast<long>(sets.size())) << P.name;
}

}  // namespace

TEST(SolverBruteForce, DoubleIntegrator) {
  for (int N = 2; N <= 4; ++N) expect_same_regions(double_integrator_mpc(N));
}

TEST(SolverBruteForce, RandomStableSystems) {
  expect_same_regions(random_stable_mpc(2, 1, 3, 5));
  expect_same_regions(random_stable_mpc(2, 2, 2, 6));
  expect_same_regions(random_stable_mpc(3, 1, 3, 7));
}

TEST(SolverBruteForce, SmallRateBasedTracking) {
  expect_same_regions(rate_tracking_mpc(1, 3));
}

// Duplicated, scaled and redundant rows: one active set per region (the first row of each
// duplicate group), the same sets as the enumeration.
TEST(SolverBruteForce, DuplicatedAndRedundantRows) {
  Problem P = empc::mpqp::test::degenerate_corner();
  // Without the cut through the corner (primal degeneracy is tested in test_solver.cpp).
  P.A.row(2) << 1, 1;
  P.b(2) = 10;
  expect_same_regions(P);
  EXPECT_EQ(solver_sets(P).size(), 9u);  // free, 4 single rows, 4 corners
}

// The balls verify checks at: the same sets as the exact enumeration (the float LPs only skip
// the clear cases), each centre inside its box, and on issue 19's (0, 0) FB problem exactly the
// solver's regions, the two slivers of unit-box radius 5e-8 and 2.5e-8 among them.
TEST(SolverBruteForce, BallsNameTheSameRegionsAndLieInsideTheBox) {
  const Problem P =
      load_problem(std::filesystem::path(EMPC_SOURCE_DIR) / "tests/mpqp/data/fb_0_0_issue19.json");
  const BruteForceBalls balls = enumerate_region_balls(P, 1e-12, -1, 2000000, 1);
  const BruteForceResult exact = enumerate_regions(P);
  ASSERT_EQ(balls.regions.size(), exact.active_sets.size());
  int thin = 0;
  for (std::size_t i = 0; i < balls.regions.size(); ++i) {
    EXPECT_EQ(balls.regions[i].active, exact.active_sets[i]);
    EXPECT_GT(balls.regions[i].radius, 0.0);
    thin += balls.regions[i].radius < 1e-7;
    EXPECT_TRUE((balls.regions[i].centre.array() >= P.theta_lb.array()).all());
    EXPECT_TRUE((balls.regions[i].centre.array() <= P.theta_ub.array()).all());
  }
  EXPECT_EQ(thin, 2);
  auto expected = exact.active_sets;
  std::sort(expected.begin(), expected.end());
  EXPECT_EQ(solver_sets(P), expected);
}

// Degenerate problems (issue 19, item 2): random air-path problems small enough to enumerate,
// with LICQ-failing sets among the candidates and rows identically tight on whole regions (the
// slack when no soft limit is active, soft limits of one state after the last move). The
// enumeration applies the lexicographic rule by its own code; it must find the solver's regions
// exactly, no more (overlapping subsets of a dependent tight set) and no fewer.
namespace {

Problem small_airpath(std::uint64_t seed, int blocks, int state_steps) {
  RandomAirpathOptions o;
  o.min_blocks = o.max_blocks = blocks;
  o.min_horizon = 6;
  o.max_horizon = 12;
  o.max_state_steps = state_steps;
  return condense_airpath(random_airpath(seed, o));
}

}  // namespace

// Agreement on the problems without slivers below the solver's reach; the enumeration's exact
// decisions (exact_region.hpp) are counted, as is LICQ failing.
TEST(SolverBruteForce, DegenerateAirpathSameRegions) {
  long licq = 0, exact = 0;
  for (const auto& [seed, blocks] : std::vector<std::pair<int, int>>{{1, 1}, {2, 1}, {4, 1}}) {
    const Problem P = small_airpath(static_cast<std::uint64_t>(seed), blocks, 3);
    const BruteForceBalls bf = enumerate_region_balls(P);
    licq += bf.licq_failures;
    exact += bf.exact_lps;
    std::vector<std::vector<int>> expected;
    for (const auto& r : bf.regions) expected.push_back(r.active);
    std::sort(expected.begin(), expected.end());
    EXPECT_EQ(solver_sets(P), expected) << P.name;
  }
  EXPECT_GT(licq, 0);
  EXPECT_GT(exact, 0);
}

// Open (issue 19): where the solver and the enumeration differ, the difference is slivers the
// solver does not reach, each confirmed by the exact rational computation: a full-dimensional
// region of unit-box radius below 1e-9 (4e-11 to 5e-10 on 1-block seed 3). Their facets are
// thinner than the solver's steps across (1e-9), so no neighbour's exploration meets them.
TEST(SolverBruteForce, DegenerateAirpathDiffersOnlyBySlivers) {
  const Problem P = small_airpath(3, 1, 3);
  const BruteForceBalls bf = enumerate_region_balls(P);
  const auto sets = solver_sets(P);
  std::vector<int> kept;
  const ScaledProblem S = scale_to_unit_box(without_duplicate_rows(P, kept));
  int missed = 0;
  for (const auto& r : bf.regions) {
    if (std::binary_search(sets.begin(), sets.end(), r.active)) continue;
    ++missed;
    RegionRows rows;  // no duplicate rows here: the same indices
    const ExactRegion x = exact_region(S.P, r.active, &rows);
    EXPECT_EQ(x.verdict, ExactRegionVerdict::Interior) << show(r.active);
    EXPECT_LT(x.radius_upper, 1e-9) << show(r.active);
    // The rows rounded from the exact ones hold a ball of the exact radius's size (the float
    // builder's rows put it below zero).
    const Ball b = chebyshev_ball(rows.A, rows.b, Eigen::VectorXd::Zero(P.p()), 10.0);
    EXPECT_GE(b.radius, x.radius_lower * (1 - 1e-3)) << show(r.active);
    EXPECT_LE(b.radius, x.radius_upper * (1 + 1e-3)) << show(r.active);
  }
  EXPECT_EQ(missed, 5);
  EXPECT_EQ(bf.regions.size(), sets.size() + 5);
}
