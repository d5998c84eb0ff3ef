#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "common/error.hpp"
#include "engine_test_support.hpp"
#include "tools/engine/engine_plant.hpp"
#include "tools/engine/engine_steady.hpp"
#include "tools/engine/engine_trace.hpp"

using namespace empc::engine;
using empc::grids::PlantInputs;

namespace {

// The published operating point (MODEL.md): 1500 rpm, 110 mg, EGR 80 %.
PlantInputs published(double vgt) {
  return {1500, 110, 80, vgt};
}

double steady_W_c(double vgt) {
  const EngineSteadyState ss(test_support::shipped());
  const SteadyResult r = ss.solve(published(vgt));
  EXPECT_TRUE(r.converged);
  return r.s.W_c;
}

struct StepSummary {
  double start, min_after, max_after, end;
};

StepSummary vgt_step(double from, double to, double seconds) {
  EnginePlant plant(test_support::shipped());
  StepSpec spec;
  spec.from = published(from);
  spec.to = published(to);
  spec.at_s = 1;
  spec.seconds = seconds;
  const auto rows = run_step(plant, spec);
  StepSummary s{rows.front().y.W_c_kg_s, 1e9, -1e9, rows.back().y.W_c_kg_s};
  for (const auto& r : rows)
    if (r.t_s > spec.at_s) {
      s.min_after = std::min(s.min_after, r.y.W_c_kg_s);
      s.max_after = std::max(s.max_after, r.y.W_c_kg_s);
    }
  return s;
}

}  // namespace

// MODEL.md: VGT 75 -> 65 % gives a non-minimum-phase W_c with a negative DC gain: W_c first falls,
// then settles above where it started.
TEST(EnginePlant, VgtStep75To65IsNonMinimumPhaseWithNegativeDcGain) {
  const StepSummary s = vgt_step(75, 65, 16);
  const double w0 = steady_W_c(75), w1 = steady_W_c(65);
  EXPECT_NEAR(s.start, w0, 1e-9 * w0);
  EXPECT_GT(w1, w0 * 1.01);                 // DC gain dW_c/du_vgt < 0 (u_vgt went down)
  EXPECT_LT(s.min_after, s.start - 0.002);  // the initial dip: wrong direction first
  EXPECT_NEAR(s.end, w1, 2e-4 * w1);        // and it settles at the new equilibrium
}

// MODEL.md: VGT 30 -> 25 % gives an overshoot with a positive DC gain: W_c falls past its new
// level, then comes back up to settle below where it started.
TEST(EnginePlant, VgtStep30To25OvershootsWithPositiveDcGain) {
  const StepSummary s = vgt_step(30, 25, 16);
  const double w0 = steady_W_c(30), w1 = steady_W_c(25);
  EXPECT_LT(w1, w0 * 0.99);                 // DC gain > 0 (sign reversal against the 75 % point)
  EXPECT_LT(s.min_after, w1 - 0.001);       // overshoot past the final value
  EXPECT_LE(s.max_after, s.start + 1e-12);  // never above the start
  EXPECT_NEAR(s.end, w1, 2e-4 * w1);
}

// The dead times are exact: a command reaches the actuator state exactly tau later. The VGT
// actuator (40 ms dead time) is untouched for two samples after a step and moving in the third;
// the EGR lags (65 ms) for three samples, moving in the fourth.
TEST(EnginePlant, DeadTimesDelayTheActuatorsExactly) {
  EnginePlant plant(test_support::shipped());
  const PlantInputs a{1200, 80, 20, 60};
  plant.reset(a);
  const State x0 = plant.state();
  const PlantInputs b{1200, 80, 60, 40};
  std::vector<State> xs;
  for (int k = 0; k < 5; ++k) {
    plant.step(b, 0.02);
    xs.push_back(plant.state());
  }
  EXPECT_DOUBLE_EQ(xs[0][kUvgt], x0[kUvgt]);
  EXPECT_DOUBLE_EQ(xs[1][kUvgt], x0[kUvgt]);
  EXPECT_LT(xs[2][kUvgt], x0[kUvgt] - 1);
  for (int k = 0; k < 3; ++k) EXPECT_DOUBLE_EQ(xs[k][kUegr1], x0[kUegr1]) << k;
  EXPECT_GT(xs[3][kUegr1], x0[kUegr1]);
  // The EGR command arrives 5 ms into the fourth sample: the lag then moves for 15 ms.
  const double expect = 20 + 40 * (1 - std::exp(-0.015 / test_support::shipped().tau_egr1));
  EXPECT_NEAR(xs[3][kUegr1], expect, 1e-4);
}

// The delay line makes the result independent of the sample time: 5 ms samples with the same
// piecewise-constant input give the 20 ms samples' states.
TEST(EnginePlant, SampleTimeDoesNotChangeTheTrajectory) {
  EnginePlant coarse(test_support::shipped()), fine(test_support::shipped());
  const PlantInputs a{1400, 120, 30, 50};
  coarse.reset(a);
  fine.reset_to_state(coarse.state(), a);
  const PlantInputs seq[] = {{1400, 120, 70, 30}, {1450, 130, 10, 80}, {1500, 90, 50, 55}};
  for (int k = 0; k < 30; ++k) {
    const PlantInputs& u = seq[(k / 7) % 3];
    coarse.step(u, 0.02);
    for (int j = 0; j < 4; ++j) fine.step(u, 0.005);
    for (int i = 0; i < kStates; ++i)
      ASSERT_NEAR(coarse.state()[i], fine.state()[i], 2e-5 * std::abs(fine.state()[i]) + 1e-7)
          << "state " << i << " at sample " << k;
  }
}

// The EGR actuator (two lags, K_egr = 1.8) overshoots a step and settles at the command.
TEST(EnginePlant, EgrActuatorOvershootsAndSettles) {
  EnginePlant plant(test_support::shipped());
  plant.reset({1500, 110, 0, 60});
  double peak = 0;
  for (int k = 0; k < 100; ++k) {
    plant.step({1500, 110, 50, 60}, 0.02);
    peak = std::max(peak, plant.signals().u_egr_act);
  }
  // Analytic peak of K e1 - (K-1) e2 for unit lags is about 1.2 here; 5 % is a safe floor.
  EXPECT_GT(peak, 50 * 1.05);
  EXPECT_NEAR(plant.signals().u_egr_act, 50, 1e-3);
}

TEST(EnginePlant, OutOfRangeInputsAreClampedAndNonFiniteRejected) {
  EnginePlant a(test_support::shipped()), b(test_support::shipped());
  a.reset({1500, 110, 80, 75});
  b.reset({1500, 110, 80, 75});
  a.step({2600, 300, 120, 10}, 0.02);
  EXPECT_TRUE(a.last_inputs_clamped());
  b.step({2000, 250, 100, 20}, 0.02);
  EXPECT_FALSE(b.last_inputs_clamped());
  for (int i = 0; i < kStates; ++i) EXPECT_DOUBLE_EQ(a.state()[i], b.state()[i]);
  EXPECT_THROW(a.step({NAN, 110, 80, 75}, 0.02), empc::InputError);
  EXPECT_THROW(a.step({1500, 110, 80, 75}, 0), empc::InputError);
}

TEST(EnginePlant, CloneIsIndependentAndIdentical) {
  EnginePlant plant(test_support::shipped());
  plant.reset({1000, 60, 40, 50});
  auto copy = plant.clone();
  const auto y1 = plant.step({1000, 70, 30, 45}, 0.02);
  const auto y2 = copy->step({1000, 70, 30, 45}, 0.02);
  EXPECT_EQ(y1.p_im_Pa, y2.p_im_Pa);
  EXPECT_EQ(y1.W_c_kg_s, y2.W_c_kg_s);
  plant.step({1000, 200, 0, 20}, 0.02);
  EXPECT_NE(plant.outputs().M_e_Nm, copy->outputs().M_e_Nm);
}
