// Merging same-law regions into convex unions: merges exactly when the union is convex, and the
// merged pieces still give every theta its region's law.
#include <gtest/gtest.h>

#include <random>

#include "explicit/locate/tree.hpp"
#include "explicit/locate/tree_eval.hpp"
#include "explicit/reduce/merge_regions.hpp"
#include "explicit/synthetic/synthetic_partition.hpp"

using namespace empc::expl;

namespace {

// The unit squares of an nx x ny grid with the given laws (row-major, x fastest).
struct Grid {
  std::vector<Eigen::MatrixXd> A;
  std::vector<Eigen::VectorXd> b;
  std::vector<int> law;
  Eigen::VectorXd lb, ub;
};

Grid square_grid(int nx, int ny, const std::vector<int>& laws) {
  Grid g;
  g.lb = Eigen::Vector2d(0, 0);
  g.ub = Eigen::Vector2d(nx, ny);
  for (int y = 0; y < ny; ++y)
    for (int x = 0; x < nx; ++x) {
      Eigen::MatrixXd A{{1, 0}, {-1, 0}, {0, 1}, {0, -1}};
      Eigen::VectorXd b{{x + 1.0, -1.0 * x, y + 1.0, -1.0 * y}};
      g.A.push_back(A);
      g.b.push_back(b);
      g.law.push_back(laws[y * nx + x]);
    }
  return g;
}

}  // namespace

TEST(TreeMerge, MergesConvexUnionsOnly) {
  // Columns of one law each (3 x 3): every column is a rectangle, so 3 pieces of 4 rows.
  {
    const Grid g = square_grid(3, 3, {0, 1, 2, 0, 1, 2, 0, 1, 2});
    const auto pieces = merge_regions(g.A, g.b, g.law, g.lb, g.ub);
    ASSERT_EQ(pieces.size(), 3u);
    for (const MergePiece& piece : pieces) {
      EXPECT_EQ(piece.members.size(), 3u);
      EXPECT_EQ(piece.A.rows(), 4);
    }
  }
  // An L of law 0 and one square of law 1: the L is not convex, so law 0 stays in two pieces.
  {
    const Grid g = square_grid(2, 2, {0, 0, 0, 1});
    const auto pieces = merge_regions(g.A, g.b, g.law, g.lb, g.ub);
    ASSERT_EQ(pieces.size(), 3u);
    int law0 = 0;
    for (const MergePiece& piece : pieces) law0 += piece.law == 0;
    EXPECT_EQ(law0, 2);
  }
  // A 2 x 2 block of one law becomes a single square.
  {
    const Grid g = square_grid(2, 2, {4, 4, 4, 4});
    const auto pieces = merge_regions(g.A, g.b, g.law, g.lb, g.ub);
    ASSERT_EQ(pieces.size(), 1u);
    EXPECT_EQ(pieces[0].A.rows(), 4);
  }
}

TEST(TreeMerge, MergedPiecesKeepTheLawsAndTheTreeLocatesThem) {
  for (bool local : {false, true}) {
    SyntheticSpec spec;
    spec.p = 3;
    spec.planes = local ? 300 : 9;
    spec.local_cuts = local;
    spec.law_pool = 6;  // few laws: many same-law neighbours
    spec.seed = 77;
    const auto part = arrangement_partition(spec);
    const ReducedPartition red =
        reduce_partition(part, spec.nu, {.law_rel_tol = 1e-9, .merge = true});
    SCOPED_TRACE(local ? "local cuts" : "arrangement");
    EXPECT_LT(red.regions.size(), part.regions.size());
    const TreeBuild built = build_tree(red);
    EXPECT_EQ(built.stats.regions, static_cast<int>(part.regions.size()));
    EXPECT_EQ(built.stats.located_regions, static_cast<int>(red.regions.size()));
    EXPECT_EQ(tree_depth(built.controller), built.stats.depth);
    std::mt19937_64 rng(3);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    for (int s = 0; s < 5000; ++s) {
      Eigen::VectorXd theta(3);
      for (int j = 0; j < 3; ++j)
        theta(j) = part.theta_lb(j) + unit(rng) * (part.theta_ub(j) - part.theta_lb(j));
      const int region = find_region(part, theta);
      if (region < 0) continue;
      // The piece holding the region contains theta, and the tree gives the region's law.
      const LocatedRegion& piece = red.regions[red.located_of[region]];
      ASSERT_LE((piece.A * theta - piece.b).maxCoeff(), 1e-9) << "sample " << s;
      ASSERT_EQ(piece.law, red.region_law[region]);
      ASSERT_EQ(locate(built.controller, theta).law, red.region_law[region]) << "sample " << s;
    }
  }
}
