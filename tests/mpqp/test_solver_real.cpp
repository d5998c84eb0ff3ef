// The offline solver on real FB and FF mpQPs exported from the shipped grid (empc compile
// --export-mpqp, tests/mpqp/data/): each one failed check_partition before the fixes of
// docs/mpqp_degeneracy.md, for one of the causes found there:
//   fb_0_4  a sliver region ({1,5,7}, width ~3e-6) jumped over by the 1e-5 step across a facet;
//   fb_0_2  slivers of width ~8e-8, below the former minimum radius 1e-7;
//   fb_6_9  active sets that satisfy LICQ (smallest singular value 1e-6 of the unit rows) but
//           were rejected by the Gram-matrix test, whose condition squares with the slack weight;
//   fb_0_1  a sliver of Chebyshev radius 5e-11 with a law of slope 2e6;
//   fb_4_0  the grid point with the most such facets; ff_3_5 the same on an FF problem.
// Each must pass every check (coverage, optimality 1e-8, overlaps, continuity, no facet without a
// neighbour), and the solver must find exactly the regions of the brute-force enumeration (an
// independent KKT solve and an exact CGAL LP per candidate active set).
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>

#include "mpqp/brute_force.hpp"
#include "mpqp/problem.hpp"
#include "solver_support.hpp"

using namespace empc::mpqp;

namespace {

Problem real_problem(const std::string& name) {
  return load_problem(std::filesystem::path(EMPC_SOURCE_DIR) / "tests/mpqp/data" / name);
}

class RealProblem : public ::testing::TestWithParam<const char*> {};

}  // namespace

TEST_P(RealProblem, PassesEveryCheck) {
  const Problem P = real_problem(GetParam());
  const auto s = test::solve_and_check(P, 20000);
  test::expect_valid(s, GetParam());
  EXPECT_EQ(s.report.facets_without_neighbour, 0) << GetParam();
}

TEST_P(RealProblem, FindsExactlyTheEnumeratedRegions) {
  const Problem P = real_problem(GetParam());
  const SolverOptions opt;
  SolverStats st;
  const Partition part = solve_mpqp(P, opt, &st);
  ASSERT_TRUE(st.complete);
  std::vector<std::vector<int>> sets;
  for (const Region& r : part.regions) sets.push_back(r.active);
  std::sort(sets.begin(), sets.end());
  auto expected = enumerate_regions(P, opt.min_radius).active_sets;
  std::sort(expected.begin(), expected.end());
  EXPECT_EQ(sets, expected) << GetParam();
  // The slivers are there (found by reg/lic diagnostics, see docs/mpqp_degeneracy.md):
  // {1,5,7} of fb_0_4 (radius 1.4e-6 in unit-box coordinates) and {3,6,8} of fb_0_1 (5e-11).
  const std::string name = GetParam();
  const std::vector<int> sliver = name == "fb_0_4.json"   ? std::vector<int>{1, 5, 7}
                                  : name == "fb_0_1.json" ? std::vector<int>{3, 6, 8}
                                                          : std::vector<int>{};
  if (!sliver.empty()) {
    EXPECT_TRUE(std::binary_search(sets.begin(), sets.end(), sliver)) << name;
  }
}

INSTANTIATE_TEST_SUITE_P(ShippedGrid, RealProblem,
                         ::testing::Values("fb_0_4.json", "fb_0_2.json", "fb_6_9.json",
                                           "fb_0_1.json", "fb_4_0.json", "ff_3_5.json"),
                         [](const auto& info) {
                           std::string n = info.param;
                           return n.substr(0, n.find('.'));
                         });
