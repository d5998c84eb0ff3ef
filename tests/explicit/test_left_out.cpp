// Thin regions through the compile step of one controller (compile_controller): the solver's
// slivers are located by the tree, and a region left out (a --min-radius above its radius) is
// reported with the error the tree makes inside it. The problems are real FB mpQPs of the shipped
// design (tests/mpqp/data, `empc compile --export-mpqp`) with slivers of unit-box radius below
// 1e-7: the compile once handed its min_radius (1e-7) to the solver, which then never found them,
// and the blob was wrong inside them while verify, checking only the solver's own centres and
// uniform samples, passed. Checked at the centres of an independent enumeration, against CGAL.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include "explicit/compile_grid.hpp"
#include "explicit/locate/tree_eval.hpp"
#include "mpqp/brute_force.hpp"
#include "mpqp/exact_qp.hpp"

using namespace empc::expl;
namespace mp = empc::mpqp;

namespace {

mp::Problem data_problem(const std::string& name) {
  return mp::load_problem(std::filesystem::path(EMPC_SOURCE_DIR) / "tests/mpqp/data" / name);
}

// The tree's first move against the exact QP's at theta (verify's relative error).
double tree_error(const ExplicitController& c, const mp::Problem& q, const Eigen::VectorXd& theta) {
  const mp::ExactQpResult r = mp::solve_qp_exact(q.H, q.f + q.F * theta, q.A, q.b + q.B * theta);
  EXPECT_EQ(r.status, mp::QpStatus::Optimal);
  const Eigen::Vector2d ref = r.z.head<2>();
  return (evaluate(c, theta) - ref).cwiseAbs().maxCoeff() /
         std::max(1.0, ref.cwiseAbs().maxCoeff());
}

CompileOptions one_thread() {
  CompileOptions o;
  o.threads = 1;
  o.quiet = true;
  return o;
}

}  // namespace

// The largest error of the tree at the centres of every region of the independent enumeration
// (brute force, not the solver), and how many of them are thinner than the old min_radius.
double worst_at_enumerated_centres(const mp::Problem& q, const ExplicitController& c, int* thin) {
  const mp::BruteForceBalls balls = mp::enumerate_region_balls(q, 1e-12, -1, 2000000, 1);
  EXPECT_FALSE(balls.regions.empty());
  double worst = 0;
  *thin = 0;
  for (const mp::BruteForceBall& r : balls.regions) {
    *thin += r.radius < 1e-7;
    worst = std::max(worst, tree_error(c, q, r.centre));
  }
  return worst;
}

// Issue 19's problem, (0, 0) 500 rpm 10 mg FB: regions {1 5 7} and {3 5 7} of unit-box radius
// 5.0e-8 and 2.5e-8. The old compile's blob was wrong there by 4.3 % and 2.1 % (its solver ran
// with min_radius 1e-7); (0, 3) 500 rpm 82 mg likewise (1.1 %).
TEST(LeftOut, TheIssuesSliversAreRightInTheCompiledTree) {
  for (const char* name : {"fb_0_0_issue19.json", "fb_0_3_issue19.json", "fb_0_2.json"}) {
    const mp::Problem q = data_problem(name);
    const CompiledController cc = compile_controller(q, one_thread());
    EXPECT_TRUE(cc.left_out.empty()) << name;
    int thin = 0;
    EXPECT_LE(worst_at_enumerated_centres(q, cc.tree.controller, &thin), 1e-8) << name;
    EXPECT_GE(thin, 2) << name << ": the problem must have slivers below the old min_radius";
    EXPECT_EQ(cc.tree.stats.unresolved_leaves, 0) << name;
  }
}

// The tree alone (no patches): a sliver's two long facets lie within side_tol of each other and
// once merged into one plane, so the sliver took a neighbour's law (1.1 % off at (0, 3)). Each
// facet now joins the nearest plane that is not already one of its own region's.
TEST(LeftOut, TheTreeKeepsASliversFacetsApart) {
  const mp::Problem q = data_problem("fb_0_3_issue19.json");
  CompileOptions o = one_thread();
  o.tree.sliver_radius = 0;  // no patches
  const CompiledController cc = compile_controller(q, o);
  EXPECT_EQ(cc.tree.stats.slivers, 0);
  int thin = 0;
  EXPECT_LE(worst_at_enumerated_centres(q, cc.tree.controller, &thin), 1e-8);
}

// Where the tree still gets a sliver wrong (fb_6_9: three adjacent slivers, 1e-4..1e-3 off at
// their centres without patches), the leaves holding its core are patched.
TEST(LeftOut, PatchesLocateTheSliversTheTreeGetsWrong) {
  const mp::Problem q = data_problem("fb_6_9.json");
  CompileOptions o = one_thread();
  o.tree.sliver_radius = 0;
  int thin = 0;
  EXPECT_GT(worst_at_enumerated_centres(q, compile_controller(q, o).tree.controller, &thin), 1e-5);
  const CompiledController cc = compile_controller(q, one_thread());
  EXPECT_GT(cc.tree.stats.slivers, 0);
  EXPECT_GT(cc.tree.stats.sliver_nodes, 0);
  EXPECT_LE(worst_at_enumerated_centres(q, cc.tree.controller, &thin), 1e-8);
}

// The tuned weights' grid (R up to 4000, Q_x up to 5e4): verify found the blob wrong at
// independent centres of (2, 5) [1 6 7] (by 26: a sliver of radius 7e-9 whose spine crosses
// cells near their walls, where the piece of the sliver in a cell held no ball of half its
// radius, so those cells were not patched), of (6, 9) [3 7 8], [6 7 8] (4e-4, likewise), and at
// the solver's own centre of (1, 6) [1 6 8] (8e-4, radius 2.7e-7: above the old sliver_radius of
// 1e-7, yet thin enough for the tree's merged planes to hand it a neighbour's law). A leaf is now
// patched when its cell holds a point of the sliver's core, and regions below 1e-6 are slivers.
TEST(LeftOut, TheTunedGridsSliversAreRightInTheCompiledTree) {
  int patched = 0;  // slivers the patches located (a tree may already give some their law)
  for (const char* name : {"fb_2_5_tuned.json", "fb_6_9_tuned.json", "fb_1_6_tuned.json"}) {
    const mp::Problem q = data_problem(name);
    const CompiledController cc = compile_controller(q, one_thread());
    EXPECT_TRUE(cc.left_out.empty()) << name;
    int thin = 0;
    EXPECT_LE(worst_at_enumerated_centres(q, cc.tree.controller, &thin), 1e-8) << name;
    double at_solver_centres = 0;
    for (const mp::Region& r : cc.partition.regions)
      at_solver_centres = std::max(at_solver_centres, tree_error(cc.tree.controller, q, r.center));
    EXPECT_LE(at_solver_centres, 1e-8) << name;
    patched += cc.tree.stats.slivers;
    EXPECT_EQ(cc.tree.stats.unresolved_leaves, 0) << name;
  }
  EXPECT_GT(patched, 0);  // the patches are exercised
}

TEST(LeftOut, ARegionLeftOutIsReportedWithTheTreesErrorInsideIt) {
  const mp::Problem q = data_problem("fb_0_0_issue19.json");
  CompileOptions o = one_thread();
  o.min_radius = 1e-7;  // the old default: the slivers go
  const CompiledController cc = compile_controller(q, o);
  ASSERT_EQ(cc.left_out.size(), 2u);
  double worst = 0;
  for (const LeftOutRegion& r : cc.left_out) {
    EXPECT_LT(r.radius, o.min_radius);
    EXPECT_GT(r.radius, 1e-8);
    EXPECT_GE(r.leaves, 1);
    ASSERT_EQ(r.worst_theta.size(), q.p());
    // The LP's maximum bounds what the tree does at the region's own centre, which is wrong.
    const double at_centre = tree_error(cc.tree.controller, q, r.centre);
    EXPECT_GT(at_centre, 1e-3);
    EXPECT_GE(r.max_error + 1e-9, at_centre);
    worst = std::max(worst, r.max_error);
  }
  EXPECT_GT(worst, 1e-2);
  EXPECT_EQ(cc.left_out.size() + static_cast<std::size_t>(cc.tree.stats.regions),
            cc.partition.regions.size());
}

// Diagnosis helper: `EMPC_LEFT_OUT_PROBLEM=p.json EMPC_LEFT_OUT_MIN_RADIUS=1e-7 test_explicit
// --gtest_also_run_disabled_tests --gtest_filter='*DISABLED_ProblemFile*'` prints the regions of
// the solver's partition with their unit-box radii, the tree's figures and what is left out.
TEST(LeftOut, DISABLED_ProblemFile) {
  const char* path = std::getenv("EMPC_LEFT_OUT_PROBLEM");
  if (!path) GTEST_SKIP() << "EMPC_LEFT_OUT_PROBLEM not set";
  const mp::Problem q = mp::load_problem(path);
  CompileOptions o = one_thread();
  if (const char* r = std::getenv("EMPC_LEFT_OUT_MIN_RADIUS")) o.min_radius = std::atof(r);
  const CompiledController cc = compile_controller(q, o);
  for (const mp::Region& r : cc.partition.regions) {
    const double unit = unit_box_radius(r, q.theta_lb, q.theta_ub);
    if (unit < 1e-5) {
      std::printf("region");
      for (int a : r.active) std::printf(" %d", a);
      std::printf(": radius %.3g (theta), %.3g (unit box), error at centre %.3g\n", r.radius, unit,
                  tree_error(cc.tree.controller, q, r.center));
    }
  }
  std::printf("%zu regions, %d laws, %d nodes, %d unresolved leaves\n", cc.partition.regions.size(),
              cc.tree.stats.unique_laws, cc.tree.stats.nodes, cc.tree.stats.unresolved_leaves);
  for (const LeftOutRegion& r : cc.left_out)
    std::printf("left out: radius %.3g, %d leaves, max error %.3g\n", r.radius, r.leaves,
                r.max_error);
}

// Diagnosis helper: `EMPC_LEFT_OUT_PROBLEM=p.json test_explicit --gtest_also_run_disabled_tests
// --gtest_filter='*DISABLED_Misses*'` compiles without and with patches and prints the solver's
// thin regions (the tree's error at their centres, and the solver's own law's against the exact
// QP: a location error has the latter small) and the enumerated regions where the tree is off.
TEST(LeftOut, DISABLED_Misses) {
  const char* path = std::getenv("EMPC_LEFT_OUT_PROBLEM");
  if (!path) GTEST_SKIP() << "EMPC_LEFT_OUT_PROBLEM not set";
  const mp::Problem q = mp::load_problem(path);
  for (double sr : {0.0, 1e-6}) {
    CompileOptions o = one_thread();
    o.tree.sliver_radius = sr;
    const CompiledController cc = compile_controller(q, o);
    std::printf("sliver_radius %g: %zu regions, %d nodes, %d slivers patched, %d nodes added\n", sr,
                cc.partition.regions.size(), cc.tree.stats.nodes, cc.tree.stats.slivers,
                cc.tree.stats.sliver_nodes);
    for (const mp::Region& r : cc.partition.regions) {
      const double unit = unit_box_radius(r, q.theta_lb, q.theta_ub);
      if (unit < 1e-6) {
        std::printf("  solver region");
        for (int a : r.active) std::printf(" %d", a);
        const mp::ExactQpResult x =
            mp::solve_qp_exact(q.H, q.f + q.F * r.center, q.A, q.b + q.B * r.center);
        const Eigen::Vector2d law = (r.K * r.center + r.k).head<2>();
        std::printf(": unit radius %.3g, error at centre %.3g, the solver's law off by %.3g\n",
                    unit, tree_error(cc.tree.controller, q, r.center),
                    (law - x.z.head<2>()).cwiseAbs().maxCoeff());
      }
    }
    const mp::BruteForceBalls balls = mp::enumerate_region_balls(q, 1e-12, -1, 2000000, 1);
    for (const mp::BruteForceBall& r : balls.regions) {
      const double e = tree_error(cc.tree.controller, q, r.centre);
      if (e > 1e-9) {
        std::printf("  MISS");
        for (int a : r.active) std::printf(" %d", a);
        std::printf(": radius %.3g error %.3g\n", r.radius, e);
      }
    }
  }
}
