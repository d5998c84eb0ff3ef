// The tree on a real mpQP partition (not a synthetic one): a random stable 4-state, 2-input MPC
// over 4 steps solved by the offline solver (the rate-based tracking MPC of mpqp/benchmarks.hpp
// has tens of thousands of regions, too many for a unit test). Its regions are thin and slanted in
// the box-normalized coordinates and neighbours compute their shared facets with rounding
// differences; a tree that treats those as crossings duplicates regions without end (the
// 269-region FB partition of the default grid once gave 230 000 nodes and 53 unresolved leaves).
#include <gtest/gtest.h>

#include <random>

#include "explicit/synthetic_partition.hpp"
#include "explicit/tree.hpp"
#include "explicit/tree_eval.hpp"
#include "mpqp/benchmarks.hpp"
#include "mpqp/solver.hpp"

using namespace empc::expl;

TEST(TreeReal, SolvedMpcPartitionIsLocatedExactlyByASmallTree) {
  const empc::mpqp::Problem problem = empc::mpqp::random_stable_mpc(4, 2, 4, 3);
  empc::mpqp::SolverOptions so;
  so.threads = 1;
  const empc::mpqp::Partition part = empc::mpqp::solve_mpqp(problem, so);
  const int n = static_cast<int>(part.regions.size());
  ASSERT_GE(n, 20) << "the test needs a partition with real structure";
  TreeOptions to;
  to.threads = 1;
  const TreeBuild built = compile_explicit(part, 2, {}, to);
  const TreeStats& st = built.stats;
  std::printf("%d regions, %d laws: %d nodes, depth %d, %d unresolved, %.3f s\n", n, st.unique_laws,
              st.nodes, st.depth, st.unresolved_leaves, st.build_seconds);
  EXPECT_EQ(st.unresolved_leaves, 0);
  EXPECT_LE(st.nodes, 40 * n);
  EXPECT_LE(st.depth, 40);
  std::string problem_text;
  EXPECT_EQ(tree_depth(built.controller, &problem_text), st.depth) << problem_text;

  // Every sampled theta inside a region reaches that region's first-move law.
  const ReducedPartition red = reduce_partition(part, 2);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const int p = static_cast<int>(part.theta_lb.size());
  int located = 0, wrong = 0;
  for (int s = 0; s < 20000; ++s) {
    Eigen::VectorXd theta(p);
    for (int j = 0; j < p; ++j)
      theta(j) = part.theta_lb(j) + unit(rng) * (part.theta_ub(j) - part.theta_lb(j));
    const int region = find_region(part, theta);
    if (region < 0) continue;
    ++located;
    if (locate(built.controller, theta).law != red.region_law[region]) ++wrong;
  }
  EXPECT_GE(located, 15000);  // infeasible parameters belong to no region
  EXPECT_EQ(wrong, 0);
}
