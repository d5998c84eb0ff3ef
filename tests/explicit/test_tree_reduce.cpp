// First-move law deduplication: the documented tolerance rule, in both directions.
#include <gtest/gtest.h>

#include "common/error.hpp"
#include "explicit/reduce/reduce.hpp"

using namespace empc::expl;

namespace {

// 1-D regions [i, i+1] of the box [0, n], with given first-move laws (nu = 1) and a second
// output row that always differs.
empc::mpqp::Partition strip(const std::vector<std::pair<double, double>>& laws) {
  empc::mpqp::Partition part;
  const int n = static_cast<int>(laws.size());
  part.theta_lb = Eigen::VectorXd::Constant(1, 0.0);
  part.theta_ub = Eigen::VectorXd::Constant(1, n);
  for (int i = 0; i < n; ++i) {
    empc::mpqp::Region r;
    r.Ath = Eigen::MatrixXd{{1.0}, {-1.0}};
    r.bth = Eigen::VectorXd{{i + 1.0, -static_cast<double>(i)}};
    r.K = Eigen::MatrixXd{{laws[i].first}, {100.0 + i}};
    r.k = Eigen::VectorXd{{laws[i].second, -3.0 * i}};
    part.regions.push_back(r);
  }
  return part;
}

}  // namespace

TEST(TreeReduce, MergesLawsWithinTheToleranceAndKeepsTheOthers) {
  // Box [0, 5]: the output scale S is max |K theta + k| over the box and the laws = 5 * 2 + 1 = 11.
  const double S = 11.0, tol = 1e-9;
  const std::vector<std::pair<double, double>> laws = {
      {2.0, 1.0},
      {2.0, 1.0 + 0.5 * tol * S},   // offset within tolerance: merged
      {2.0 + 0.05 * tol * S, 1.0},  // slope 0.05 tol S -> 0.25 tol S over [0, 5]: merged
      {2.0, 1.0 + 2.0 * tol * S},   // offset beyond: kept
      {2.0 + 0.3 * tol * S, 1.0},   // 0.3 tol S * 5 = 1.5 tol S: kept
  };
  const ReducedPartition red = reduce_partition(
      strip(laws), 1, {.law_rel_tol = tol, .law_abs_tol = 1.0});  // no absolute cap
  ASSERT_EQ(red.laws.size(), 3u);
  EXPECT_NEAR(red.output_scale(0), S, 1e-6);
  EXPECT_EQ(red.region_law[0], 0);
  EXPECT_EQ(red.region_law[1], 0);
  EXPECT_EQ(red.region_law[2], 0);
  EXPECT_EQ(red.region_law[3], 1);
  EXPECT_EQ(red.region_law[4], 2);
  EXPECT_EQ(red.law_regions[0], (std::vector<int>{0, 1, 2}));
  // The stored law is a representative (the first region's), cut to the first nu rows.
  EXPECT_EQ(red.laws[0].K.rows(), 1);
  EXPECT_EQ(red.laws[0].K(0, 0), 2.0);
  // Every region's law is within tol * S of its stored law over the whole box.
  for (std::size_t i = 0; i < laws.size(); ++i) {
    ExplicitLaw own{Eigen::MatrixXd::Constant(1, 1, laws[i].first),
                    Eigen::VectorXd::Constant(1, laws[i].second)};
    const Eigen::VectorXd d =
        max_law_difference(own, red.laws[red.region_law[i]], red.theta_lb, red.theta_ub);
    EXPECT_LE(d(0), tol * S);
  }
}

TEST(TreeReduce, DoesNotChainNearEqualLaws) {
  // Each law is within tolerance of the previous, but the third is not within tolerance of the
  // first: it must not join the first's group through the second.
  const double S = 1.0 + 1.6e-9, tol = 1e-9;
  const ReducedPartition red =
      reduce_partition(strip({{0.0, 1.0}, {0.0, 1.0 + 0.8e-9}, {0.0, 1.0 + 1.6e-9}}), 1,
                       {.law_rel_tol = tol, .law_abs_tol = 1.0});
  ASSERT_NEAR(red.output_scale(0), S, 1e-12);
  ASSERT_EQ(red.laws.size(), 2u);
  EXPECT_EQ(red.region_law[1], 0);
  EXPECT_EQ(red.region_law[2], 1);
}

TEST(TreeReduce, SteepLawsAreMergedOnlyWithinTheAbsoluteCap) {
  // One steep law makes the output scale huge (S = 2e6 * 4 over [0, 4], as at a grid point where a
  // valve has almost no authority): the relative rule alone would take laws 1e-5 apart as one,
  // moves verify would find 1e-5 off. With the cap (1e-9 by default) they stay apart, and laws
  // within the cap are still merged.
  const std::vector<std::pair<double, double>> laws = {
      {2e6, 0.0}, {0.0, 1.0}, {0.0, 1.0 + 1e-5}, {0.0, 1.0 + 4e-10}};
  const ReducedPartition capped = reduce_partition(strip(laws), 1);
  EXPECT_EQ(capped.output_scale(0), 8e6);
  ASSERT_EQ(capped.laws.size(), 3u);
  EXPECT_NE(capped.region_law[1], capped.region_law[2]);
  EXPECT_EQ(capped.region_law[3], capped.region_law[1]);
  ReduceOptions relative_only;
  relative_only.law_abs_tol = 1.0;
  const ReducedPartition loose = reduce_partition(strip(laws), 1, relative_only);
  EXPECT_EQ(loose.region_law[2], loose.region_law[1]);  // what the cap prevents
}

TEST(TreeReduce, OnlyTheFirstMoveRowsCount) {
  // Same first row everywhere, different later rows: one law with nu = 1, three with nu = 2.
  const auto part = strip({{1.0, 0.0}, {1.0, 0.0}, {1.0, 0.0}});
  EXPECT_EQ(reduce_partition(part, 1).laws.size(), 1u);
  EXPECT_EQ(reduce_partition(part, 2).laws.size(), 3u);
}

TEST(TreeReduce, RejectsBadInput) {
  auto part = strip({{1.0, 0.0}});
  EXPECT_THROW(reduce_partition(part, 3), empc::InputError);  // only 2 outputs
  EXPECT_THROW(reduce_partition(part, 0), empc::InputError);
  part.theta_ub(0) = -1;
  EXPECT_THROW(reduce_partition(part, 1), empc::InputError);
}
