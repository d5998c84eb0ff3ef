// The solver's regions against brute-force enumeration of every candidate active set (an
// independent KKT solve and an exact LP per candidate): the same active sets, no more, no fewer.
#include <gtest/gtest.h>

#include <algorithm>
#include <string>

#include "degenerate_problems.hpp"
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
