// Figures of the tree builder on synthetic partitions (not run by default: it measures, it does
// not check speed). Run:
//   ./build/tests/test_explicit --gtest_also_run_disabled_tests --gtest_filter='*TreeFigures*'
// EMPC_TREE_FIGURES="p:planes:pool:local,..." overrides the cases (pool 0: regions / 4; local 1:
// local cuts, 0: arrangement); EMPC_TREE_EXACT, EMPC_TREE_SAMPLE and EMPC_TREE_CUT_WEIGHT set
// TreeOptions' exact_candidates, approx_sample and cut_weight.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>

#include "explicit/synthetic_partition.hpp"
#include "explicit/tree.hpp"
#include "explicit/tree_eval.hpp"

using namespace empc::expl;

TEST(TreeFigures, DISABLED_SyntheticArrangements) {
  std::string cases =
      "4:16:0:0,4:34:0:0,8:12:0:0,8:17:0:0,4:1000:0:1,4:10000:0:1,8:1000:0:1,8:10000:0:1";
  if (const char* env = std::getenv("EMPC_TREE_FIGURES")) cases = env;
  std::stringstream list(cases);
  std::string item;
  std::printf("%5s %3s %6s %8s %6s %8s %6s %6s %10s %8s %8s %9s\n", "kind", "p", "planes",
              "regions", "laws", "nodes", "depth", "cand", "lp_calls", "gen_s", "tree_s",
              "kB(f32)");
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
    TreeOptions options;
    if (const char* env = std::getenv("EMPC_TREE_EXACT")) options.exact_candidates = std::atoi(env);
    if (const char* env = std::getenv("EMPC_TREE_SAMPLE")) options.approx_sample = std::atoi(env);
    if (const char* env = std::getenv("EMPC_TREE_CUT_WEIGHT")) options.cut_weight = std::atof(env);
    const TreeBuild built = compile_explicit(part, spec.nu, {}, options);
    std::printf("%5s %3d %6d %8d %6d %8d %6d %6d %10ld %8.2f %8.2f %9.1f\n", local ? "cuts" : "arr",
                spec.p, spec.planes, built.stats.regions, built.stats.unique_laws,
                built.stats.nodes, built.stats.depth, built.stats.candidate_planes,
                built.stats.lp_calls, gen, built.stats.build_seconds,
                built.stats.bytes_float32 / 1024.0);
    EXPECT_EQ(tree_depth(built.controller), built.stats.depth);
  }
}
