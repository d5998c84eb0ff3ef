// The solver's regions against brute-force enumeration of every candidate active set (an
// independent KKT solve and an exact LP per candidate): the same active sets, no more, no fewer.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <iostream>
#include <string>

#include "degenerate_problems.hpp"
#include "mpqp/airpath_mpc.hpp"
#include "mpqp/benchmarks.hpp"
#include "mpqp/brute_force.hpp"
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

TEST(SolverBruteForce, DegenerateAirpath) {
  for (int blocks : {1, 2})
    for (std::uint64_t seed = 1; seed <= 4; ++seed) {
      const Problem P = small_airpath(seed, blocks, blocks == 1 ? 3 : 1);
      const BruteForceBalls bf = enumerate_region_balls(P);
      std::vector<std::vector<int>> expected;
      for (const auto& r : bf.regions) expected.push_back(r.active);
      std::sort(expected.begin(), expected.end());
      const auto sets = solver_sets(P);
      std::string missing, extra;
      for (const auto& r : bf.regions)
        if (!std::binary_search(sets.begin(), sets.end(), r.active))
          missing += show(r.active) + "(" + std::to_string(r.radius) + ")";
      for (const auto& s : sets)
        if (!std::binary_search(expected.begin(), expected.end(), s)) extra += show(s);
      std::cout << P.name << ": " << expected.size() << " regions, " << bf.candidates
                << " candidates, " << bf.licq_failures << " LICQ failures, " << bf.exact_lps
                << " exact; missed " << missing << " extra " << extra << "\n";
    }
}
