// The tree on a real mpQP partition (not a synthetic one): a random stable 4-state, 2-input MPC
// over 4 steps solved by the offline solver (the rate-based tracking MPC of mpqp/benchmarks.hpp
// has tens of thousands of regions, too many for a unit test). Its regions are thin and slanted in
// the box-normalized coordinates and neighbours compute their shared facets with rounding
// differences; a tree that treats those as crossings duplicates regions without end (the
// 269-region FB partition of the default grid once gave 230 000 nodes and 53 unresolved leaves).
#include <gtest/gtest.h>

#include <filesystem>
#include <random>

#include "explicit/locate/tree.hpp"
#include "explicit/locate/tree_eval.hpp"
#include "explicit/synthetic/synthetic_partition.hpp"
#include "mpqp/benchmarks.hpp"
#include "mpqp/problem.hpp"
#include "mpqp/qp_dense.hpp"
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

TEST(TreeReal, DegenerateCellsOfTheShippedFbPartitionAreLocatedExactly) {
  // The shipped design's FB mpQP at grid point (6, 10), 1625 rpm 250 mg (exported by `empc
  // compile --export-mpqp`). Deep in the tree a cell meets region [2, 5] while several path
  // planes touch it; the tree's dense LP once returned an "optimum" outside the rows there, put
  // the region on one side only, and the parameter below (well inside it, 0.028 from its
  // facets) got the law of [1, 2]: u_vgt 24.4 instead of -11.4. An optimum is now checked
  // against the rows, and a failed LP keeps the region on both sides.
  const empc::mpqp::Problem q = empc::mpqp::load_problem(std::filesystem::path(EMPC_SOURCE_DIR) /
                                                         "tests/explicit/data/fb_6_10.json");
  empc::mpqp::SolverOptions so;
  so.threads = 1;
  so.min_radius = 1e-7;  // as the compile keeps them
  const empc::mpqp::Partition part = empc::mpqp::solve_mpqp(q, so);
  TreeOptions to;
  to.threads = 1;
  const TreeBuild built = compile_explicit(part, 2, {}, to);
  const empc::mpqp::DenseQp qp(q.H, q.A);
  const auto first_move = [&](const Eigen::VectorXd& th) {
    const empc::mpqp::QpResult r = qp.solve(q.f + q.F * th, q.b + q.B * th, {});
    EXPECT_EQ(r.status, empc::mpqp::QpStatus::Optimal);
    return Eigen::Vector2d(r.z.head<2>());
  };
  Eigen::VectorXd recorded(8);
  recorded << 0.051536490268633134, -0.026002088723352024, -2.828978543596373, 0.2876215509077465,
      1.529065314461807, 0.19339705038160618, 0.12930710718517513, 75.62510744626863;
  EXPECT_LT((evaluate(built.controller, recorded) - first_move(recorded)).cwiseAbs().maxCoeff(),
            1e-8);
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  int wrong = 0;
  for (int s = 0; s < 20000; ++s) {
    Eigen::VectorXd th(8);
    for (int k = 0; k < 8; ++k) th(k) = q.theta_lb(k) + unit(rng) * (q.theta_ub(k) - q.theta_lb(k));
    const Eigen::Vector2d ref = first_move(th);
    if ((evaluate(built.controller, th) - ref).cwiseAbs().maxCoeff() >
        1e-8 * std::max(1.0, ref.cwiseAbs().maxCoeff()))
      ++wrong;
  }
  EXPECT_EQ(wrong, 0);
}
