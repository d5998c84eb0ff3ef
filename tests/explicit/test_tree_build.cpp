// Point-location trees: every sampled theta must reach the law of the region that contains it
// (found by scanning the regions), and the depth must be what the stats say and within bounds.
#include <gtest/gtest.h>

#include <random>

#include "explicit/locate/tree.hpp"
#include "explicit/locate/tree_eval.hpp"
#include "explicit/locate/tree_stats_json.hpp"
#include "explicit/synthetic/synthetic_partition.hpp"

using namespace empc::expl;

namespace {

// Samples the box uniformly and checks the tree against the region scan, first move included.
void expect_locates(const empc::mpqp::Partition& part, int nu, const TreeBuild& built, int samples,
                    std::uint64_t seed) {
  const ReducedPartition red = reduce_partition(part, nu);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const int p = static_cast<int>(part.theta_lb.size());
  int located = 0;
  for (int s = 0; s < samples; ++s) {
    Eigen::VectorXd theta(p);
    for (int j = 0; j < p; ++j)
      theta(j) = part.theta_lb(j) + unit(rng) * (part.theta_ub(j) - part.theta_lb(j));
    const int region = find_region(part, theta);
    if (region < 0) continue;  // on a boundary within rounding: no unique owner
    ++located;
    const TreeLookup hit = locate(built.controller, theta);
    ASSERT_EQ(hit.law, red.region_law[region]) << "sample " << s << " region " << region;
    const Eigen::VectorXd expected =
        part.regions[region].K.topRows(nu) * theta + part.regions[region].k.head(nu);
    ASSERT_LE((evaluate(built.controller, theta) - expected).cwiseAbs().maxCoeff(), 1e-12);
  }
  EXPECT_GE(located, samples * 99 / 100);  // the cells cover the box
}

void expect_consistent_depth(const TreeBuild& built, int bound) {
  std::string problem;
  const int depth = tree_depth(built.controller, &problem);
  ASSERT_GE(depth, 0) << problem;
  EXPECT_EQ(depth, built.stats.depth);
  EXPECT_LE(depth, bound);
  EXPECT_LE(depth, built.stats.candidate_planes);
  EXPECT_EQ(built.stats.nodes, static_cast<int>(built.controller.nodes.size()));
  EXPECT_EQ(built.stats.nodes, 2 * built.stats.leaves - 1);  // a full binary tree
  EXPECT_EQ(built.stats.unresolved_leaves, 0);
}

empc::mpqp::Region box_region(const Eigen::VectorXd& lo, const Eigen::VectorXd& hi) {
  const int p = static_cast<int>(lo.size());
  empc::mpqp::Region r;
  r.Ath.resize(2 * p, p);
  r.bth.resize(2 * p);
  r.Ath.setZero();
  for (int j = 0; j < p; ++j) {
    r.Ath(2 * j, j) = 1;
    r.bth(2 * j) = hi(j);
    r.Ath(2 * j + 1, j) = -1;
    r.bth(2 * j + 1) = -lo(j);
  }
  return r;
}

// The explicit solution of min 1/2 |z|^2 - theta'z s.t. -1 <= z <= 1 over theta in [-3, 3]^p:
// z = clamp(theta), 3^p regions (each coordinate below, inside or above [-1, 1]).
empc::mpqp::Partition saturation_partition(int p) {
  empc::mpqp::Partition part;
  part.theta_lb = Eigen::VectorXd::Constant(p, -3.0);
  part.theta_ub = Eigen::VectorXd::Constant(p, 3.0);
  int count = 1;
  for (int j = 0; j < p; ++j) count *= 3;
  for (int code = 0; code < count; ++code) {
    Eigen::VectorXd lo(p), hi(p);
    Eigen::MatrixXd K = Eigen::MatrixXd::Zero(p, p);
    Eigen::VectorXd k = Eigen::VectorXd::Zero(p);
    for (int j = 0, c = code; j < p; ++j, c /= 3) {
      const int piece = c % 3;  // 0: z_j = -1, 1: z_j = theta_j, 2: z_j = 1
      lo(j) = piece == 0 ? -3.0 : piece == 1 ? -1.0 : 1.0;
      hi(j) = piece == 0 ? -1.0 : piece == 1 ? 1.0 : 3.0;
      if (piece == 1) K(j, j) = 1;
      k(j) = piece == 0 ? -1.0 : piece == 2 ? 1.0 : 0.0;
    }
    empc::mpqp::Region r = box_region(lo, hi);
    // Drop the rows that are faces of the box (the partition's regions are irredundant within
    // it, but the box faces are legitimately part of them; keep them to test that path too).
    r.K = K;
    r.k = k;
    r.center = 0.5 * (lo + hi);
    r.radius = 1;
    part.regions.push_back(r);
  }
  return part;
}

// The same in 1-D, written out: [-3, -1] z = -1, [-1, 1] z = theta, [1, 3] z = 1, with a second
// output (a later move) that differs in every region.
empc::mpqp::Partition saturation_1d() {
  empc::mpqp::Partition part;
  part.theta_lb = Eigen::VectorXd{{-3.0}};
  part.theta_ub = Eigen::VectorXd{{3.0}};
  const double bounds[3][2] = {{-3, -1}, {-1, 1}, {1, 3}};
  const double slope[3] = {0, 1, 0}, offset[3] = {-1, 0, 1};
  for (int i = 0; i < 3; ++i) {
    empc::mpqp::Region r;
    r.Ath = Eigen::MatrixXd{{1.0}, {-1.0}};
    r.bth = Eigen::VectorXd{{bounds[i][1], -bounds[i][0]}};
    r.K = Eigen::MatrixXd{{slope[i]}, {0.5 * i}};
    r.k = Eigen::VectorXd{{offset[i], 2.0 - i}};
    part.regions.push_back(r);
  }
  return part;
}

}  // namespace

TEST(TreeBuild, OneDimensionalSaturationIsTheOptimalTree) {
  const auto part = saturation_1d();
  const TreeBuild built = compile_explicit(part, 1);
  EXPECT_EQ(built.stats.regions, 3);
  EXPECT_EQ(built.stats.unique_laws, 3);
  EXPECT_EQ(built.stats.nodes, 5);
  EXPECT_EQ(built.stats.depth, 2);
  expect_consistent_depth(built, 2);
  expect_locates(part, 1, built, 2000, 1);
  // Exactly at the breakpoints the laws agree (the optimizer is continuous).
  for (double t : {-1.0, 1.0})
    EXPECT_NEAR(evaluate(built.controller, Eigen::VectorXd::Constant(1, t))(0), t, 1e-12);
  // Outside the box theta is clamped.
  const Eigen::VectorXd far = Eigen::VectorXd::Constant(1, 10.0);
  EXPECT_TRUE(locate(built.controller, far).clamped);
  EXPECT_NEAR(evaluate(built.controller, far)(0), 1.0, 1e-12);
}

TEST(TreeBuild, SharedFirstMoveLawsShareLeaves) {
  // 2-D saturation: 9 regions; the first move is z_1 only, which depends on theta_1 alone, so the
  // tree needs only the planes theta_1 = -1 and theta_1 = 1 (3 leaves), never theta_2's.
  const auto part = saturation_partition(2);
  const TreeBuild one = compile_explicit(part, 1);
  EXPECT_EQ(one.stats.regions, 9);
  EXPECT_EQ(one.stats.unique_laws, 3);
  EXPECT_EQ(one.stats.leaves, 3);
  EXPECT_EQ(one.stats.depth, 2);
  for (const TreeNode& node : one.controller.nodes)
    if (node.left >= 0) {
      EXPECT_EQ(node.a(1), 0.0);
    }
  expect_locates(part, 1, one, 3000, 2);
  // With both outputs as the first move all 9 laws differ: 9 leaves.
  const TreeBuild both = compile_explicit(part, 2);
  EXPECT_EQ(both.stats.unique_laws, 9);
  EXPECT_EQ(both.stats.leaves, 9);
  expect_consistent_depth(both, 4);
  expect_locates(part, 2, both, 3000, 3);
}

TEST(TreeBuild, ArrangementPartitionsAreLocatedExactly) {
  struct Case {
    int p, planes, pool;
  };
  for (const Case c : {Case{1, 8, 3}, Case{2, 12, 5}, Case{3, 10, 20}, Case{4, 9, 40}}) {
    SyntheticSpec spec;
    spec.p = c.p;
    spec.planes = c.planes;
    spec.law_pool = c.pool;
    spec.seed = 100 + c.p;
    const auto part = arrangement_partition(spec);
    ASSERT_GT(part.regions.size(), static_cast<std::size_t>(c.planes)) << "p " << c.p;
    for (const SplitRule rule : {SplitRule::Regions, SplitRule::Laws}) {
      TreeOptions to;
      to.split_rule = rule;
      const TreeBuild built = compile_explicit(part, spec.nu, {}, to);
      SCOPED_TRACE(rule == SplitRule::Laws ? "laws rule" : "regions rule");
      SCOPED_TRACE("p " + std::to_string(c.p) + ", " + std::to_string(part.regions.size()) +
                   " regions");
      EXPECT_LE(built.stats.unique_laws, c.pool);
      EXPECT_EQ(built.stats.regions, static_cast<int>(part.regions.size()));
      // Only the arrangement's planes are facets (besides the box faces), so they bound the depth.
      EXPECT_LE(built.stats.candidate_planes, c.planes);
      expect_consistent_depth(built, c.planes);
      expect_locates(part, spec.nu, built, 10000, 7 + c.p);
      EXPECT_EQ(built.stats.bytes_float64, controller_bytes(built.controller, 8));
      const nlohmann::json report = to_json(built.stats);
      EXPECT_EQ(report["depth"], built.stats.depth);
      EXPECT_EQ(report["nodes"], built.stats.nodes);
      EXPECT_LT(built.stats.bytes_float32, built.stats.bytes_float64);
    }
  }
}

TEST(TreeBuild, LocalCutPartitionsAreLocatedExactly) {
  // Facets local to a few regions, nearly all distinct (as in an mpQP partition): the candidate
  // planes number about the regions, and region-vs-plane sides need the exact cell tests.
  for (int p : {2, 3, 5}) {
    SyntheticSpec spec;
    spec.p = p;
    spec.planes = 300;
    spec.law_pool = 60;
    spec.local_cuts = true;
    spec.seed = 200 + p;
    const auto part = arrangement_partition(spec);
    ASSERT_EQ(part.regions.size(), 301u);
    for (const SplitRule rule : {SplitRule::Regions, SplitRule::Laws}) {
      TreeOptions to;
      to.split_rule = rule;
      const TreeBuild built = compile_explicit(part, spec.nu, {}, to);
      SCOPED_TRACE(rule == SplitRule::Laws ? "laws rule" : "regions rule");
      SCOPED_TRACE("p " + std::to_string(p));
      EXPECT_GT(built.stats.candidate_planes, 250);
      expect_consistent_depth(built, built.stats.candidate_planes);
      expect_locates(part, spec.nu, built, 10000, 30 + p);
    }
  }
}

TEST(TreeBuild, ToleratesGapsAndOverlapsBetweenRegions) {
  // A solver's regions meet only up to rounding: shift every facet by +-1e-7 (overlaps for some
  // regions, gaps for others). The tree must still terminate, and theta clear of the slivers
  // must get its region's law.
  SyntheticSpec spec;
  spec.p = 3;
  spec.planes = 200;
  spec.law_pool = 30;
  spec.local_cuts = true;
  spec.seed = 9;
  auto part = arrangement_partition(spec);
  std::mt19937_64 rng(11);
  for (auto& r : part.regions) r.bth.array() += (rng() % 2 ? 1e-7 : -1e-7);
  const TreeBuild built = compile_explicit(part, spec.nu);
  std::string problem;
  ASSERT_EQ(tree_depth(built.controller, &problem), built.stats.depth) << problem;
  EXPECT_LE(built.stats.depth, built.stats.candidate_planes);
  const ReducedPartition red = reduce_partition(part, spec.nu);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  int checked = 0;
  for (int s = 0; s < 5000; ++s) {
    Eigen::VectorXd theta(3);
    for (int j = 0; j < 3; ++j)
      theta(j) = part.theta_lb(j) + unit(rng) * (part.theta_ub(j) - part.theta_lb(j));
    // Owned by exactly one region even with a 1e-6 margin: away from every sliver.
    int owners = 0, region = -1;
    for (std::size_t i = 0; i < part.regions.size(); ++i)
      if (((part.regions[i].Ath * theta - part.regions[i].bth).array() <= 1e-6).all()) {
        ++owners;
        region = static_cast<int>(i);
      }
    if (owners != 1) continue;
    ++checked;
    ASSERT_EQ(locate(built.controller, theta).law, red.region_law[region]) << "sample " << s;
  }
  EXPECT_GT(checked, 4500);
}

TEST(TreeBuild, SyntheticPartitionTilesTheBox) {
  // The reference of the tests above: regions disjoint and covering (checked by sampling).
  SyntheticSpec spec;
  spec.p = 3;
  spec.planes = 8;
  for (bool local : {false, true}) {
    spec.local_cuts = local;
    const auto part = arrangement_partition(spec);
    std::mt19937_64 rng(5);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    for (int s = 0; s < 3000; ++s) {
      Eigen::VectorXd theta(3);
      for (int j = 0; j < 3; ++j)
        theta(j) = part.theta_lb(j) + unit(rng) * (part.theta_ub(j) - part.theta_lb(j));
      int owners = 0;
      for (const auto& r : part.regions) owners += ((r.Ath * theta - r.bth).array() <= 0).all();
      EXPECT_EQ(owners, 1) << "sample " << s;
    }
    for (const auto& r : part.regions) {
      EXPECT_GT(r.radius, 0);
      EXPECT_LE((r.Ath * r.center - r.bth).maxCoeff(), -r.radius + 1e-9);
    }
  }
}

TEST(TreeBuild, NodeBudgetStopsTheTreeAndSaysSo) {
  // A tree over its node budget stops at the level that would exceed it: the open cells become
  // leaves with their most frequent law, counted as unresolved, and the stats say truncated.
  SyntheticSpec spec;
  spec.p = 3;
  spec.planes = 10;
  spec.law_pool = 20;
  spec.seed = 103;
  const auto part = arrangement_partition(spec);
  const TreeBuild full = compile_explicit(part, spec.nu);
  EXPECT_FALSE(full.stats.truncated);
  ASSERT_GT(full.stats.nodes, 40);
  TreeOptions small;
  small.max_nodes = full.stats.nodes / 4;
  const TreeBuild cut = compile_explicit(part, spec.nu, {}, small);
  EXPECT_TRUE(cut.stats.truncated);
  EXPECT_LE(cut.stats.nodes, small.max_nodes);
  EXPECT_GT(cut.stats.unresolved_leaves, 0);
  EXPECT_EQ(cut.stats.leaves * 2 - 1, cut.stats.nodes);  // still a full binary tree
  EXPECT_TRUE(to_json(cut.stats)["truncated"].get<bool>());
  // the budget is checked a level ahead (every open cell might split): room for that
  TreeOptions ample;
  ample.max_nodes = 3 * full.stats.nodes;
  EXPECT_EQ(compile_explicit(part, spec.nu, {}, ample).stats.nodes, full.stats.nodes);
}
