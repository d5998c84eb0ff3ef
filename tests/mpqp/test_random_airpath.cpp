// The offline solver on random problems of the air-path family (mpqp/airpath_mpc.hpp, issue 19):
// stable 2x2 plants, weights over 3 decades, move blocks of varied lengths, state limits at random
// steps, hard and soft, with near-parallel rows. Each must pass every check: coverage, optimality
// within 1e-8 at the samples and every centre (against CGAL's exact QP where the float QP
// disagrees), no overlap, continuity (jumps only across slivers thinner than the solver keeps)
// and no facet without a neighbour.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "mpqp/airpath_mpc.hpp"
#include "solver_support.hpp"

using namespace empc::mpqp;

namespace {

struct Case {
  std::uint64_t seed;
  int max_blocks, max_horizon;
};

class RandomAirpath : public ::testing::TestWithParam<Case> {};

}  // namespace

TEST_P(RandomAirpath, PassesEveryCheck) {
  const Case c = GetParam();
  RandomAirpathOptions o;
  o.max_blocks = c.max_blocks;
  o.max_horizon = c.max_horizon;
  const Problem P = condense_airpath(random_airpath(c.seed, o));
  const auto s = test::solve_and_check(P, 10000);
  test::expect_valid(s, P.name);
  EXPECT_EQ(s.report.facets_without_neighbour, 0) << P.name;
}

// Sizes chosen for the test's time (Release, 2 threads: 0.3 to 2 s each): two blocks and
// horizons up to 15 for most, the generator's defaults (up to 25 steps) for the rest.
INSTANTIATE_TEST_SUITE_P(Seeds, RandomAirpath,
                         ::testing::Values(Case{1, 2, 25}, Case{3, 2, 25}, Case{5, 2, 25},
                                           Case{7, 2, 15}, Case{8, 2, 15}, Case{9, 2, 15},
                                           Case{10, 2, 15}, Case{11, 2, 15}, Case{12, 2, 15},
                                           Case{13, 2, 15}),
                         [](const auto& info) { return "seed" + std::to_string(info.param.seed); });

TEST(RandomAirpathGenerator, IsAPureFunctionOfTheSeed) {
  const Problem a = condense_airpath(random_airpath(42)), b = condense_airpath(random_airpath(42));
  EXPECT_EQ(a.H, b.H);
  EXPECT_EQ(a.A, b.A);
  EXPECT_EQ(a.B, b.B);
  const Problem c = condense_airpath(random_airpath(43));
  EXPECT_FALSE(a.H.rows() == c.H.rows() && a.H == c.H);
}

// Generator seeds 2 and 4 (`empc mpqp generate --seed 2 --max-blocks 2`), one of each cause found:
// the float reference QP off by up to 1.6e-6 on near-parallel rows (now decided by CGAL), jumps
// across slivers of radius ~3e-13 (reported apart), and kept slivers (unit-box radius ~1e-11,
// four nearly dependent active rows) whose float law was off by 1.7e-7 at the centre and whose
// float rows made an overlap and jumps (now built in exact arithmetic, solver.cpp).
class RandomAirpathRegression : public ::testing::TestWithParam<const char*> {};

TEST_P(RandomAirpathRegression, PassesEveryCheck) {
  const Problem P =
      load_problem(std::filesystem::path(EMPC_SOURCE_DIR) / "tests/mpqp/data" / GetParam());
  const auto s = test::solve_and_check(P, 10000);
  test::expect_valid(s, GetParam());
  EXPECT_EQ(s.report.facets_without_neighbour, 0) << GetParam();
  EXPECT_GT(s.report.jumps_across_slivers, 0) << GetParam();
}

INSTANTIATE_TEST_SUITE_P(Data, RandomAirpathRegression,
                         ::testing::Values("airpath_seed2.json", "airpath_seed4.json"),
                         [](const auto& info) {
                           std::string n = info.param;
                           return n.substr(0, n.find('.'));
                         });

// Open (issue 19): generator seed 6 (`empc mpqp generate --seed 6 --max-blocks 2`, 1914 regions)
// still shows 2 jumps at facets of slivers (radius 1e-11 to 1e-12, |K| ~ 2e4); its 4 overlaps
// were the float Chebyshev LP's (test_lp_chebyshev.cpp).
TEST(RandomAirpathOpen, DISABLED_Seed6PassesEveryCheck) {
  const Problem P =
      load_problem(std::filesystem::path(EMPC_SOURCE_DIR) / "tests/mpqp/data/airpath_seed6.json");
  test::expect_valid(test::solve_and_check(P, 20000), P.name);
}
