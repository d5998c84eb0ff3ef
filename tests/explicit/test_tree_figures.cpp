// Figures of the tree builder on synthetic partitions (not run by default: it measures, it does
// not check speed). Run:
//   ./build/tests/test_explicit --gtest_also_run_disabled_tests --gtest_filter='*TreeFigures*'
// EMPC_TREE_FIGURES="p:planes:pool:local,..." overrides the cases (pool 0: regions / 4; local 1:
// local cuts, 0: arrangement); EMPC_TREE_EXACT, EMPC_TREE_SAMPLE and EMPC_TREE_CUT_WEIGHT set
// TreeOptions' exact_candidates, approx_sample and cut_weight; EMPC_TREE_MERGE=1 merges regions.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <random>
#include <sstream>
#include <string>

#include "explicit/locate/tree.hpp"
#include "explicit/locate/tree_eval.hpp"
#include "explicit/synthetic/synthetic_partition.hpp"
#include "mpqp/partition_io.hpp"

using namespace empc::expl;

namespace {

TreeOptions tree_options_from_env() {
  TreeOptions options;
  if (const char* env = std::getenv("EMPC_TREE_EXACT")) options.exact_candidates = std::atoi(env);
  if (const char* env = std::getenv("EMPC_TREE_SAMPLE")) options.approx_sample = std::atoi(env);
  if (const char* env = std::getenv("EMPC_TREE_CUT_WEIGHT")) options.cut_weight = std::atof(env);
  return options;
}

ReduceOptions reduce_options_from_env() {
  ReduceOptions reduce;
  const char* merge = std::getenv("EMPC_TREE_MERGE");
  reduce.merge = merge != nullptr && std::atoi(merge) != 0;
  return reduce;
}

}  // namespace

TEST(TreeFigures, DISABLED_SyntheticArrangements) {
  std::string cases =
      "4:16:0:0,4:34:0:0,8:12:0:0,8:17:0:0,4:1000:0:1,4:10000:0:1,8:1000:0:1,8:10000:0:1";
  if (const char* env = std::getenv("EMPC_TREE_FIGURES")) cases = env;
  std::stringstream list(cases);
  std::string item;
  std::printf("%5s %3s %6s %8s %6s %8s %6s %6s %10s %8s %8s %9s %7s %8s %7s\n", "kind", "p",
              "planes", "regions", "laws", "nodes", "depth", "cand", "lp_calls", "gen_s", "tree_s",
              "kB(f32)", "pieces", "total_s", "cpu_s");
  while (std::getline(list, item, ',')) {
    SyntheticSpec spec;
    int pool = 0, local = 0;
    ASSERT_EQ(std::sscanf(item.c_str(), "%d:%d:%d:%d", &spec.p, &spec.planes, &pool, &local), 4)
        << item;
    spec.local_cuts = local != 0;
    spec.seed = 42;
    const auto t0 = std::chrono::steady_clock::now();
    spec.law_pool = pool > 0 ? pool : 1;
    auto part = arrangement_partition(spec);
    if (pool == 0) {
      // Re-draw with a pool of a quarter of the cells (the geometry is the same for a seed).
      spec.law_pool = std::max(1, static_cast<int>(part.regions.size()) / 4);
      part = arrangement_partition(spec);
    }
    const double gen = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const TreeOptions options = tree_options_from_env();
    const ReduceOptions reduce = reduce_options_from_env();
    const auto t1 = std::chrono::steady_clock::now();
    const std::clock_t c1 = std::clock();
    const TreeBuild built = compile_explicit(part, spec.nu, reduce, options);
    const double total =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
    const double cpu = static_cast<double>(std::clock() - c1) / CLOCKS_PER_SEC;
    std::printf("%5s %3d %6d %8d %6d %8d %6d %6d %10ld %8.2f %8.2f %9.1f %7d %8.2f %7.2f\n",
                local ? "cuts" : "arr", spec.p, spec.planes, built.stats.regions,
                built.stats.unique_laws, built.stats.nodes, built.stats.depth,
                built.stats.candidate_planes, built.stats.lp_calls, gen, built.stats.build_seconds,
                built.stats.bytes_float32 / 1024.0, built.stats.located_regions, total, cpu);
    EXPECT_EQ(tree_depth(built.controller), built.stats.depth);
    // A spot check of correctness (the tests proper sample 10^4 points on smaller partitions).
    const ReducedPartition red = reduce_partition(part, spec.nu, reduce);
    std::mt19937_64 rng(1);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    int wrong = 0;
    for (int s = 0; s < 1000; ++s) {
      Eigen::VectorXd theta(spec.p);
      for (int j = 0; j < spec.p; ++j)
        theta(j) = part.theta_lb(j) + unit(rng) * (part.theta_ub(j) - part.theta_lb(j));
      const int region = find_region(part, theta);
      if (region >= 0 && locate(built.controller, theta).law != red.region_law[region]) ++wrong;
    }
    EXPECT_EQ(wrong, 0);
  }
}

// The tree of a real partition file (from `empc mpqp solve`), with the options above:
//   EMPC_TREE_PARTITION=part.json ./build/tests/test_explicit --gtest_also_run_disabled_tests
//     --gtest_filter='*TreeFigures.DISABLED_PartitionFile*'
// It prints the tree's figures, and checks the located law at 10^4 points of the box.
TEST(TreeFigures, DISABLED_PartitionFile) {
  const char* path = std::getenv("EMPC_TREE_PARTITION");
  if (path == nullptr) GTEST_SKIP() << "set EMPC_TREE_PARTITION";
  const empc::mpqp::Partition part = empc::mpqp::load_partition(path);
  const TreeOptions options = tree_options_from_env();
  const ReduceOptions reduce = reduce_options_from_env();
  const TreeBuild built = compile_explicit(part, 2, reduce, options);
  std::printf(
      "regions %d located %d laws %d nodes %d leaves %d depth %d candidates %d lp %ld "
      "exact %ld unresolved %d seconds %.3f\n",
      built.stats.regions, built.stats.located_regions, built.stats.unique_laws, built.stats.nodes,
      built.stats.leaves, built.stats.depth, built.stats.candidate_planes, built.stats.lp_calls,
      built.stats.exact_lp_calls, built.stats.unresolved_leaves, built.stats.build_seconds);
  // Mean and worst number of plane tests over 10^4 points of the box, and law errors.
  const ReducedPartition red = reduce_partition(part, 2, reduce);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  int wrong = 0, inside = 0;
  for (int s = 0; s < 10000; ++s) {
    Eigen::VectorXd theta(part.theta_lb.size());
    for (int j = 0; j < theta.size(); ++j)
      theta(j) = part.theta_lb(j) + unit(rng) * (part.theta_ub(j) - part.theta_lb(j));
    const int region = find_region(part, theta);
    if (region < 0) continue;
    ++inside;
    if (locate(built.controller, theta).law != red.region_law[region]) ++wrong;
  }
  std::printf("samples in regions %d, wrong law %d\n", inside, wrong);
  EXPECT_EQ(wrong, 0);
}
