// What a step does with bad or out-of-range inputs: NaN/inf hold the last command, rho and theta
// are clamped onto the grid and the boxes, and each is flagged.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "explicit/synthetic/synthetic_table.hpp"
#include "runtime_fixture.hpp"

namespace empc::test {
namespace {

expl::ControllerTable table() {
  expl::SyntheticTableSpec spec;
  spec.n_speed = 3;
  spec.n_fuel = 3;
  spec.depth = 4;
  return expl::synthetic_table(spec);
}

TEST(StepFlags, NonFiniteInputsHoldTheLastCommandAndLeaveTheStateAlone) {
  const expl::ControllerTable t = table();
  const std::vector<std::uint8_t> blob = expl::write_blob(t, expl::BlobScalar::Float64);
  empc_ctrl c = init_or_fail(blob);
  expl::TableController ref(t);
  InputWalk walk(t, 21);
  const double bad[] = {std::numeric_limits<double>::quiet_NaN(),
                        std::numeric_limits<double>::infinity(),
                        -std::numeric_limits<double>::infinity()};
  empc_outputs last{};
  for (int k = 0; k < 600; ++k) {
    const expl::TableStepInput in = walk.next();
    empc_inputs cin = to_c(in);
    if (k % 7 == 3) {
      // spoil one input of six; the reference never sees this step
      double* fields[] = {&cin.p_im, &cin.x_egr, &cin.speed, &cin.fuel, &cin.r_p_im, &cin.r_x_egr};
      *fields[k % 6] = bad[k % 3];
      empc_outputs out;
      ASSERT_EQ(empc_step(&c, &cin, &out), EMPC_OK);
      EXPECT_EQ(out.flags, EMPC_F_BAD_INPUT);
      EXPECT_EQ(out.u_egr, last.u_egr);
      EXPECT_EQ(out.u_vgt, last.u_vgt);
      EXPECT_EQ(out.du0[0], 0.0);
      continue;
    }
    empc_outputs out;
    ASSERT_EQ(empc_step(&c, &cin, &out), EMPC_OK);
    EXPECT_FALSE(out.flags & EMPC_F_BAD_INPUT);
    const expl::TableStepOutput want = ref.step(in);
    EXPECT_NEAR(out.u_egr, want.u[0], 1e-12) << k;
    EXPECT_NEAR(out.u_vgt, want.u[1], 1e-12) << k;
    last = out;
  }
}

TEST(StepFlags, BadInputBeforeAnyStepHoldsTheIdleSteadyStateOrTheResetCommand) {
  const expl::ControllerTable t = table();
  const std::vector<std::uint8_t> blob = expl::write_blob(t, expl::BlobScalar::Float64);
  empc_ctrl c = init_or_fail(blob);
  empc_inputs in{NAN, 0.3, 1000, 20, 1.2, 0.3, EMPC_MODE_FB};
  empc_outputs out;
  ASSERT_EQ(empc_step(&c, &in, &out), EMPC_OK);
  EXPECT_EQ(out.u_egr, t.nodes[0].u_ss[0]);
  EXPECT_EQ(out.u_vgt, t.nodes[0].u_ss[1]);
  empc_reset_to(&c, 12.5, 77.0);
  ASSERT_EQ(empc_step(&c, &in, &out), EMPC_OK);
  EXPECT_EQ(out.u_egr, 12.5);
  EXPECT_EQ(out.u_vgt, 77.0);
}

TEST(StepFlags, RhoOutsideTheGridIsClampedOntoItsEdge) {
  const expl::ControllerTable t = table();
  const std::vector<std::uint8_t> blob = expl::write_blob(t, expl::BlobScalar::Float64);
  for (const double speed : {t.speed_rpm.front() - 300, t.speed_rpm.back() + 1e6}) {
    empc_ctrl outside = init_or_fail(blob), edge = init_or_fail(blob);
    empc_inputs in{1.2, 0.3, speed, 40, 1.25, 0.28, EMPC_MODE_MPC_FF};
    empc_inputs at = in;
    at.speed = speed < t.speed_rpm.front() ? t.speed_rpm.front() : t.speed_rpm.back();
    for (int k = 0; k < 5; ++k) {
      empc_outputs a, b;
      ASSERT_EQ(empc_step(&outside, &in, &a), EMPC_OK);
      ASSERT_EQ(empc_step(&edge, &at, &b), EMPC_OK);
      EXPECT_TRUE(a.flags & EMPC_F_RHO_CLAMPED);
      EXPECT_FALSE(b.flags & EMPC_F_RHO_CLAMPED);
      EXPECT_EQ(a.u_egr, b.u_egr);
      EXPECT_EQ(a.u_vgt, b.u_vgt);
      in.p_im += 0.01;
      at.p_im += 0.01;
    }
  }
}

TEST(StepFlags, ThetaOutsideTheBoxIsClampedAndFlagged) {
  const expl::ControllerTable t = table();
  const std::vector<std::uint8_t> blob = expl::write_blob(t, expl::BlobScalar::Float64);
  // The FB box allows |e_p_im| <= 1.5: a set-point 3 bar away is clamped. The result is the
  // law at the clamped theta, which the reference computes from the box directly.
  empc_ctrl c = init_or_fail(blob);
  expl::TableController ref(t);
  expl::TableStepInput in;
  in.x = Eigen::Vector2d(1.2, 0.3);
  in.r = Eigen::Vector2d(4.2, 0.3);
  in.speed_rpm = 1500;
  in.fuel_mg = 60;
  in.mode = expl::FeedforwardMode::None;
  const empc_inputs cin = to_c(in);
  empc_outputs out;
  ASSERT_EQ(empc_step(&c, &cin, &out), EMPC_OK);
  EXPECT_TRUE(out.flags & EMPC_F_THETA_FB_CLAMPED);
  EXPECT_FALSE(out.flags & EMPC_F_THETA_FF_CLAMPED);
  const expl::TableStepOutput want = ref.step(in);
  EXPECT_NEAR(out.du0[0], want.du0[0], 1e-12);
  EXPECT_NEAR(out.du0[1], want.du0[1], 1e-12);
  // and the same theta on the box's face gives the same move, without the flag
  const expl::GridNodeTables& g = t.nodes[4];
  Eigen::VectorXd theta(8);
  theta << 0, 0, 1.2 - 4.2, 0, 1.2, 0.3, g.u_ss;
  bool clamped = false;
  const Eigen::Vector2d on_face = expl::evaluate_explicit(g.fb[0], theta, &clamped);
  EXPECT_TRUE(clamped);
  theta[2] = g.fb[0].theta_lb[2];
  EXPECT_EQ(expl::evaluate_explicit(g.fb[0], theta, &clamped), on_face);
  EXPECT_FALSE(clamped);
  // an FF reference far away is clamped in the FF box
  empc_inputs ff = cin;
  ff.mode = EMPC_MODE_MPC_FF;
  ff.r_p_im = 1.2;
  ff.r_x_egr = 0.99;
  empc_ctrl c2 = init_or_fail(blob);
  ASSERT_EQ(empc_step(&c2, &ff, &out), EMPC_OK);
  EXPECT_TRUE(out.flags & EMPC_F_THETA_FF_CLAMPED);
}

TEST(StepFlags, CommandsStayWithinTheLimits) {
  const expl::ControllerTable t = table();
  const std::vector<std::uint8_t> blob = expl::write_blob(t, expl::BlobScalar::Float64);
  empc_ctrl c = init_or_fail(blob);
  InputWalk walk(t, 22);
  bool clamped = false;
  for (int k = 0; k < 2000; ++k) {
    empc_inputs in = to_c(walk.next());
    if (k % 50 == 0) empc_reset_to(&c, (k % 100) ? 150.0 : -50.0, 50.0);  // start outside
    empc_outputs out;
    ASSERT_EQ(empc_step(&c, &in, &out), EMPC_OK);
    EXPECT_GE(out.u_egr, t.u_min[0]);
    EXPECT_LE(out.u_egr, t.u_max[0]);
    EXPECT_GE(out.u_vgt, t.u_min[1]);
    EXPECT_LE(out.u_vgt, t.u_max[1]);
    clamped = clamped || (out.flags & EMPC_F_U_CLAMPED);
  }
  EXPECT_TRUE(clamped);
}

TEST(StepFlags, ModeSwitchIsBumpless) {
  // Switching the feedforward on does not add u_ff to the command at once: ubar = u_prev.
  const expl::ControllerTable t = table();
  const std::vector<std::uint8_t> blob = expl::write_blob(t, expl::BlobScalar::Float64);
  empc_ctrl c = init_or_fail(blob);
  empc_reset_to(&c, 40, 40);
  empc_inputs in{1.5, 0.2, 1500, 60, 1.5, 0.2, EMPC_MODE_FB};
  empc_outputs fb, lut;
  ASSERT_EQ(empc_step(&c, &in, &fb), EMPC_OK);
  in.mode = EMPC_MODE_LUT_FF;
  ASSERT_EQ(empc_step(&c, &in, &lut), EMPC_OK);
  EXPECT_GT(std::abs(lut.u_ff[0]), 10.0);
  EXPECT_NEAR(lut.u_egr, fb.u_egr + lut.du0[0], 1e-12);
}

}  // namespace
}  // namespace empc::test
