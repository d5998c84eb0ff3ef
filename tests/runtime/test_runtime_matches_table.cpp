// empc_step, locating theta in the blob's trees, computes what the same step computes with the
// ControllerTable's own trees as the corners' law (TableController: empc_step_with with
// evaluate_explicit): the blob (breadth-first trees, deduplicated records, float32 rounding) loses
// nothing but the rounding.
#include <gtest/gtest.h>

#include <cmath>

#include "empc/blob_format.h"
#include "explicit/synthetic/synthetic_table.hpp"
#include "rounded_table.hpp"
#include "runtime_fixture.hpp"

namespace empc::test {
namespace {

using expl::BlobScalar;
using expl::FeedforwardMode;

// The largest difference between runtime and reference over `steps` steps of an input walk.
double max_difference(const expl::ControllerTable& run_table,
                      const expl::ControllerTable& ref_table, BlobScalar scalar, int steps,
                      std::uint64_t seed, int* flags_seen = nullptr) {
  const std::vector<std::uint8_t> blob = expl::write_blob(run_table, scalar);
  empc_ctrl c = init_or_fail(blob);
  expl::TableController ref(ref_table);
  InputWalk walk(ref_table, seed);
  double worst = 0;
  int flags = 0;
  for (int k = 0; k < steps; ++k) {
    const expl::TableStepInput in = walk.next();
    const empc_inputs cin = to_c(in);
    empc_outputs out;
    EXPECT_EQ(empc_step(&c, &cin, &out), EMPC_OK);
    const expl::TableStepOutput want = ref.step(in);
    EXPECT_EQ(out.flags, want.flags) << "step " << k;
    EXPECT_EQ(static_cast<int>(out.levels), want.levels) << "step " << k;
    for (int i = 0; i < 2; ++i) {
      worst = std::max({worst, std::abs(out.u_egr - want.u[0]), std::abs(out.u_vgt - want.u[1]),
                        std::abs(out.u_ff[i] - want.u_ff[i]), std::abs(out.du0[i] - want.du0[i])});
    }
    flags |= static_cast<int>(out.flags);
  }
  if (flags_seen) *flags_seen = flags;
  return worst;
}

TEST(RuntimeMatchesTable, Float64OnAllModesAndVariants) {
  for (const bool two : {false, true}) {
    expl::SyntheticTableSpec spec;
    spec.n_speed = 2;
    spec.n_fuel = 3;
    spec.depth = 4;
    spec.two_variants = two;
    spec.seed = two ? 7 : 3;
    const expl::ControllerTable t = expl::synthetic_table(spec);
    int flags = 0;
    EXPECT_LT(max_difference(t, t, BlobScalar::Float64, 3000, 11, &flags), 1e-12);
    // the walk reached the situations the flags stand for, so they were compared too
    EXPECT_TRUE(flags & EMPC_F_RHO_CLAMPED);
    EXPECT_TRUE(flags & EMPC_F_THETA_FB_CLAMPED);
    EXPECT_TRUE(flags & EMPC_F_INFEASIBLE_NODE);
    EXPECT_EQ(two, (flags & EMPC_F_VARIANT1) != 0);
  }
}

TEST(RuntimeMatchesTable, Float64OnALargerGrid) {
  expl::SyntheticTableSpec spec;
  spec.n_speed = 9;
  spec.n_fuel = 11;
  spec.depth = 7;
  spec.laws = 20;
  spec.seed = 5;
  const expl::ControllerTable t = expl::synthetic_table(spec);
  EXPECT_LT(max_difference(t, t, BlobScalar::Float64, 3000, 12), 1e-12);
}

// Every tree one leaf: the blob has no split records at all (each root names its law), which
// init must accept and the step must run without descending.
TEST(RuntimeMatchesTable, TreesThatAreOneLeaf) {
  expl::SyntheticTableSpec spec;
  spec.n_speed = 2;
  spec.n_fuel = 3;
  spec.depth = 0;
  spec.two_variants = true;
  const expl::ControllerTable t = expl::synthetic_table(spec);
  const std::vector<std::uint8_t> blob = expl::write_blob(t, BlobScalar::Float64);
  std::uint32_t splits = 0;
  for (int i = 3; i >= 0; --i) splits = splits << 8 | blob[EMPC_H_N_TREE_NODES + i];
  ASSERT_EQ(splits, 0u);
  EXPECT_LT(max_difference(t, t, BlobScalar::Float64, 1000, 14), 1e-12);
}

// Lattice leaves (every other leaf, 5 of the controller's laws, up to 4 masks per output, random):
// the blob's records and the runtime's max-min give the C++ reference's moves, in float64 and as
// the rounded table in float32; every step's counted work stays within the header's bound.
TEST(RuntimeMatchesTable, LatticeLeavesFloat64AndFloat32) {
  expl::SyntheticTableSpec spec;
  spec.n_speed = 3;
  spec.n_fuel = 3;
  spec.depth = 3;
  spec.laws = 8;
  spec.lattice_laws = 5;
  spec.lattice_terms = 4;
  spec.two_variants = true;
  spec.seed = 21;
  const expl::ControllerTable t = expl::synthetic_table(spec);
  EXPECT_LT(max_difference(t, t, BlobScalar::Float64, 3000, 15), 1e-12);
  EXPECT_LT(max_difference(t, rounded_to_float(t), BlobScalar::Float32, 3000, 16), 1e-12);
  const std::vector<std::uint8_t> blob = expl::write_blob(t, BlobScalar::Float32);
  empc_ctrl c = init_or_fail(blob);
  empc_info info;
  ASSERT_EQ(empc_get_info(&c, &info), EMPC_OK);
  ASSERT_EQ(info.max_lattice_laws, 5u);
  ASSERT_GE(info.max_lattice_terms, 1u);
  InputWalk walk(t, 17);
  long lattice_steps = 0;
  for (int k = 0; k < 2000; ++k) {
    const empc_inputs in = to_c(walk.next());
    empc_outputs out;
    ASSERT_EQ(empc_step(&c, &in, &out), EMPC_OK);
    // per tree kind and corner: the deepest tree, then one law or a lattice of at most 5
    const std::uint32_t trees = in.mode == EMPC_MODE_MPC_FF ? 2 : 1;
    const std::uint32_t p_sum = EMPC_P_FB + (trees == 2 ? EMPC_P_FF : 0);
    EXPECT_LE(out.levels, 4 * trees * info.max_depth);
    EXPECT_LE(out.laws, 4 * trees * info.max_lattice_laws);
    EXPECT_LE(out.macs, 4 * p_sum * (info.max_depth + EMPC_NU * info.max_lattice_laws));
    EXPECT_GE(out.laws, 4 * trees);
    if (out.laws > 4 * trees) ++lattice_steps;
  }
  EXPECT_GT(lattice_steps, 500);  // the walk ended at lattice leaves often
}

TEST(RuntimeMatchesTable, Float32IsTheRoundedTableExactly) {
  expl::SyntheticTableSpec spec;
  spec.depth = 5;
  spec.two_variants = true;
  const expl::ControllerTable t = expl::synthetic_table(spec);
  EXPECT_LT(max_difference(t, rounded_to_float(t), BlobScalar::Float32, 3000, 13), 1e-12);
}

// Against the unrounded table, a float32 blob differs by the rounding of its coefficients only.
// Branching is made moot (one law per controller) so the figure is the rounding error of one
// step from the same state; it is printed for the report.
TEST(RuntimeMatchesTable, Float32ErrorOfOneStepIsBounded) {
  expl::SyntheticTableSpec spec;
  spec.depth = 5;
  spec.one_law = true;
  const expl::ControllerTable t = expl::synthetic_table(spec);
  const std::vector<std::uint8_t> blob = expl::write_blob(t, BlobScalar::Float32);
  empc_ctrl c = init_or_fail(blob);
  expl::TableController ref(t);
  InputWalk walk(t, 14);
  double worst = 0, worst_rel = 0;
  for (int k = 0; k < 2000; ++k) {
    const expl::TableStepInput in = walk.next();
    const Eigen::Vector2d u0(std::fmod(k * 7.3, 100.0), std::fmod(k * 3.1, 100.0));
    empc_reset_to(&c, u0[0], u0[1]);
    ref.reset_to(u0);
    const empc_inputs cin = to_c(in);
    empc_outputs out;
    ASSERT_EQ(empc_step(&c, &cin, &out), EMPC_OK);
    const expl::TableStepOutput want = ref.step(in);
    const double e =
        std::max({std::abs(out.u_egr - want.u[0]), std::abs(out.u_vgt - want.u[1]),
                  std::abs(out.u_ff[0] - want.u_ff[0]), std::abs(out.u_ff[1] - want.u_ff[1])});
    worst = std::max(worst, e);
    worst_rel = std::max(worst_rel, e / (1.0 + want.u.cwiseAbs().maxCoeff()));
  }
  std::printf(
      "float32 blob, one step: max |u - u_ref|, |u_ff - u_ff_ref| = %.3g %% (relative %.3g)\n",
      worst, worst_rel);
  EXPECT_LT(worst, 1e-4);  // a few float32 ulps of the 0..100 % commands
  EXPECT_GT(worst, 0.0);   // the rounding is really there: the comparison is not vacuous
}

// A table small enough to follow by hand: one grid cell, FB trees of one hyperplane
// (dx_p_im <= 0 -> law L, else law R), FF trees of one leaf.
TEST(RuntimeMatchesTable, HandComputedSteps) {
  expl::ControllerTable t;
  t.speed_rpm = {1000, 2000};
  t.fuel_mg = {10, 20};
  t.u_min = Eigen::Vector2d(0, 0);
  t.u_max = Eigen::Vector2d(100, 100);
  expl::ExplicitController fb;
  fb.theta_lb = Eigen::VectorXd::Constant(8, -1000);
  fb.theta_ub = Eigen::VectorXd::Constant(8, 1000);
  expl::TreeNode root;
  root.a = Eigen::VectorXd::Zero(8);
  root.a[0] = 1;  // dx_p_im <= 0
  root.left = 1;
  root.right = 2;
  expl::TreeNode left, right;
  left.law = 0;
  right.law = 1;
  fb.nodes = {root, left, right};
  expl::ExplicitLaw L, R;
  L.K = Eigen::MatrixXd::Zero(2, 8);
  L.K(0, 2) = -10;  // du_egr = -10 e_p_im + 1
  L.k = Eigen::Vector2d(1, 0);
  R.K = Eigen::MatrixXd::Zero(2, 8);
  R.K(1, 0) = 100;  // du_vgt = 100 dx_p_im - 2
  R.k = Eigen::Vector2d(0, -2);
  fb.laws = {L, R};
  expl::ExplicitController ff;
  ff.theta_lb = Eigen::VectorXd::Constant(4, -10);
  ff.theta_ub = Eigen::VectorXd::Constant(4, 10);
  ff.nodes.resize(1);
  ff.nodes[0].law = 0;
  expl::ExplicitLaw F;
  F.K = Eigen::MatrixXd::Zero(2, 4);
  F.K(0, 2) = 5;   // ut_egr = 5 rt_p_im
  F.K(1, 0) = 20;  // ut_vgt = 20 xt_p_im
  F.k = Eigen::Vector2d(0, 0);
  ff.laws = {F};
  for (int n = 0; n < 4; ++n) {
    expl::GridNodeTables g;
    g.x_ss = Eigen::Vector2d(1.5, 0.2);
    g.u_ss = Eigen::Vector2d(40 + 10 * n, 50);  // corners differ in u_ss only
    g.A = Eigen::Matrix2d::Identity() * 0.5;
    g.B = Eigen::Matrix2d::Zero();
    g.Bf = Eigen::Vector2d::Zero();
    g.fb = {fb};
    g.ff = {ff};
    t.nodes.push_back(g);
  }
  const std::vector<std::uint8_t> blob = expl::write_blob(t, BlobScalar::Float64);
  empc_ctrl c = init_or_fail(blob);
  empc_reset_to(&c, 30, 60);
  // centre of the cell: all weights 1/4, u_ss = (40+50+60+70)/4 = 55
  empc_inputs in{1.6, 0.2, 1500, 15, 1.5, 0.2, EMPC_MODE_LUT_FF};
  empc_outputs out;
  ASSERT_EQ(empc_step(&c, &in, &out), EMPC_OK);
  // first step: dx = 0 -> law L; e_p = 0.1 -> du_egr = -10 * 0.1 + 1 = 0; ubar = u_prev
  EXPECT_NEAR(out.u_ff[0], 55, 1e-12);
  EXPECT_NEAR(out.du0[0], 0, 1e-12);
  EXPECT_NEAR(out.u_egr, 30, 1e-12);
  EXPECT_NEAR(out.u_vgt, 60, 1e-12);
  EXPECT_EQ(out.levels, 4u);              // one level in each of the four corners' FB trees
  EXPECT_EQ(out.macs, 4u * (8 + 2 * 8));  // per corner: one hyperplane and the law's two rows
  double x_ss[2], u_ss[2];
  ASSERT_EQ(empc_steady_state(&c, 1500, 15, x_ss, u_ss), EMPC_OK);
  EXPECT_NEAR(u_ss[0], 55, 1e-12);
  EXPECT_NEAR(x_ss[0], 1.5, 1e-12);
  ASSERT_EQ(empc_steady_state(&c, 99999, -5, x_ss, u_ss), EMPC_OK);  // clamped to node (1, 0)
  EXPECT_NEAR(u_ss[0], 60, 1e-12);  // node index 1 * 2 + 0 = 2: 40 + 10 * 2
  EXPECT_EQ(out.flags, EMPC_F_FIRST_STEP);
  // second step: p_im rises 0.01 -> law R: du_vgt = 100 * 0.01 - 2 = -1; rho moves to the corner
  // node (1, 1): u_ff = 70, so ubar_egr = 30 + 70 - 55 = 45
  in.p_im = 1.61;
  in.speed = 2000;
  in.fuel = 20;
  ASSERT_EQ(empc_step(&c, &in, &out), EMPC_OK);
  EXPECT_NEAR(out.u_ff[0], 70, 1e-12);
  EXPECT_NEAR(out.u_egr, 45, 1e-12);
  EXPECT_NEAR(out.u_vgt, 59, 1e-12);
  // FF MPC mode from a standing start: x_ff = x, so xt_p_im = 0.1 and rt_p_im = 0.1 at every
  // corner: u_ff = (70 + 0.5, 50 + 2); ubar = u_prev; e = 0, dx = 0 -> law L: du = (1, 0)
  empc_reset_to(&c, 30, 60);
  in = empc_inputs{1.6, 0.2, 2000, 20, 1.6, 0.2, EMPC_MODE_MPC_FF};
  ASSERT_EQ(empc_step(&c, &in, &out), EMPC_OK);
  EXPECT_NEAR(out.u_ff[0], 70.5, 1e-12);
  EXPECT_NEAR(out.u_ff[1], 52, 1e-12);
  EXPECT_NEAR(out.u_egr, 31, 1e-12);
  EXPECT_NEAR(out.u_vgt, 60, 1e-12);
  // the FF model moved to x_ss + 0.5 (x_ff - x_ss) = 1.55: xt_p_im = 0.05 -> u_ff_vgt = 51, so
  // ubar_vgt = 60 + 51 - 52 = 59; ubar_egr = 31 and du_egr = 1 again
  ASSERT_EQ(empc_step(&c, &in, &out), EMPC_OK);
  EXPECT_NEAR(out.u_ff[1], 51, 1e-12);
  EXPECT_NEAR(out.u_egr, 32, 1e-12);
  EXPECT_NEAR(out.u_vgt, 59, 1e-12);
}

}  // namespace
}  // namespace empc::test
