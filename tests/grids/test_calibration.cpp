// Calibration against a smooth synthetic steady-state map with a lambda-like smoke limit.
#include <gtest/gtest.h>

#include <cmath>

#include "grids/calibration.hpp"
#include "test_plants.hpp"

namespace g = empc::grids;
using empc::grids::test::SyntheticSteady;

namespace {

g::CalibrationSettings settings() {
  g::CalibrationSettings s;
  s.lambda_target = 1.45;
  s.dp_pump_max_bar = 0.8;
  s.omega_t_max_rad_s = 20000;
  s.p_em_max_bar = 4.0;
  s.x_egr_max = 0.35;
  s.pump_weight = 0.05;
  s.lambda_target_full_load = 1.25;
  s.valve_weight = 0.01;
  s.scan = 7;
  s.max_evals = 200;
  s.margin = {0, 0};  // the tests below that are not about margins search the whole travel
  return s;
}

// The calibration's search box, written out: the travel less the margins.
Eigen::Vector2d box_lo(const g::CalibrationSettings& s) {
  return s.u_min + s.margin;
}
Eigen::Vector2d box_hi(const g::CalibrationSettings& s) {
  return s.u_max - s.margin;
}

// What the calibration maximises, written out independently of grids/calibration.cpp.
double objective(const g::PlantOutputs& y, const Eigen::Vector2d& u,
                 const g::CalibrationSettings& s) {
  return y.x_egr - s.pump_weight * (y.p_em_Pa - y.p_im_Pa) / 1e5 - s.valve_weight * u(0) / 100;
}

// Independent reference: the best feasible point of a dense lattice over the search box.
double brute_force_best(const SyntheticSteady& m, double n_e, double fuel,
                        const g::CalibrationSettings& s) {
  double best = -1e9;
  for (int a = 0; a <= 400; ++a)
    for (int b = 0; b <= 400; ++b) {
      g::PlantInputs in;
      in.n_e_rpm = n_e;
      in.u_delta_mg = fuel;
      in.u_egr_pct = box_lo(s)(0) + (box_hi(s)(0) - box_lo(s)(0)) * a / 400.0;
      in.u_vgt_pct = box_lo(s)(1) + (box_hi(s)(1) - box_lo(s)(1)) * b / 400.0;
      const auto y = m.steady(in).y;
      if (g::calibration_constraints(y, in.u_egr_pct, s).maxCoeff() <= 0)
        best = std::max(best, objective(y, Eigen::Vector2d(in.u_egr_pct, in.u_vgt_pct), s));
    }
  return best;
}

}  // namespace

TEST(Calibration, LandsOnTheSmokeLimitAtHighLoad) {
  const SyntheticSteady m;
  const auto s = settings();
  const auto r = g::calibrate_point(m, 1500, 150, s);
  ASSERT_TRUE(r.feasible) << r.note;
  // At this load the EGR cap is out of reach: the smoke limit is what bounds EGR.
  EXPECT_LT(r.steady.y.x_egr, s.x_egr_max - 0.01);
  EXPECT_NEAR(r.steady.y.lambda_O, s.lambda_target, 2e-3);
  EXPECT_LE(r.max_violation, 1e-4);
  // At least as good as the lattice optimum (up to the lattice's own resolution).
  EXPECT_GE(objective(r.steady.y, r.u, s), brute_force_best(m, 1500, 150, s) - 2e-3);
}

TEST(Calibration, LowLoadIsBoundedByTheEgrCap) {
  const SyntheticSteady m;
  const auto s = settings();
  const auto r = g::calibrate_point(m, 1500, 40, s);
  ASSERT_TRUE(r.feasible) << r.note;
  EXPECT_NEAR(r.steady.y.x_egr, s.x_egr_max, 1e-3);
  EXPECT_GT(r.steady.y.lambda_O, s.lambda_target);
  EXPECT_GE(objective(r.steady.y, r.u, s), brute_force_best(m, 1500, 40, s) - 2e-3);
}

TEST(Calibration, WarmStartGivesTheSameAnswer) {
  const SyntheticSteady m;
  const auto s = settings();
  const auto cold = g::calibrate_point(m, 1200, 120, s);
  const Eigen::Vector2d warm = cold.u + Eigen::Vector2d(3, -2);
  const auto hot = g::calibrate_point(m, 1200, 120, s, &warm);
  ASSERT_TRUE(cold.feasible && hot.feasible);
  EXPECT_NEAR(objective(cold.steady.y, cold.u, s), objective(hot.steady.y, hot.u, s), 1e-3);
}

TEST(Calibration, ReducesTheMarginNearFullLoad) {
  const SyntheticSteady m;
  const auto s = settings();
  // Somewhere along the fuel axis lambda 1.45 is out of reach while 1.25 is not.
  bool seen = false;
  for (double fuel = 100; fuel <= 200 && !seen; fuel += 5) {
    const auto r = g::calibrate_point(m, 900, fuel, s);
    if (r.feasible && r.lambda_target == s.lambda_target_full_load) {
      seen = true;
      EXPECT_NE(r.note.find("margin reduced"), std::string::npos) << r.note;
      EXPECT_GE(r.steady.y.lambda_O, s.lambda_target_full_load - 1e-3);
      EXPECT_LT(r.steady.y.lambda_O, s.lambda_target);
    }
  }
  EXPECT_TRUE(seen);
}

TEST(Calibration, ReportsAnUnreachableSmokeLimit) {
  const SyntheticSteady m;
  const auto s = settings();
  // So much fuel that even full boost with EGR closed leaves lambda below the target.
  const auto r = g::calibrate_point(m, 600, 400, s);
  EXPECT_FALSE(r.feasible);
  EXPECT_GT(r.max_violation, 0);
  EXPECT_NE(r.note.find("constraints"), std::string::npos) << r.note;
}

TEST(Calibration, DrivingPressureBoundAppliesOnlyWhereTheValveIsOpen) {
  auto s = settings();
  g::PlantOutputs y;
  y.p_im_Pa = 1.5e5;
  y.p_em_Pa = 1.6e5;  // dp 0.1 bar
  y.x_egr = 0.1;
  y.lambda_O = 2;
  y.omega_t_rad_s = 5000;
  EXPECT_EQ(g::calibration_constraints(y, 50, s)(5), -1.0);  // bound off (0)
  s.dp_egr_min_bar = 0.3;
  // Closed valve: no EGR, the driving pressure does not matter.
  EXPECT_LE(g::calibration_constraints(y, 0, s)(5), 0.0);
  // Open past the phase-in: the full shortfall in bar; half way in: half of it.
  EXPECT_NEAR(g::calibration_constraints(y, 50, s)(5), 0.2, 1e-12);
  EXPECT_NEAR(g::calibration_constraints(y, g::kEgrOpenPct / 2, s)(5), 0.1, 1e-12);
  y.p_em_Pa = 2.0e5;  // dp 0.5 bar: met
  EXPECT_LT(g::calibration_constraints(y, 50, s)(5), 0.0);
}

TEST(Calibration, KeepsTheEgrDrivingPressureWhereEgrIsUsed) {
  const SyntheticSteady m;
  auto s = settings();
  const auto free = g::calibrate_point(m, 1500, 40, s);
  ASSERT_TRUE(free.feasible) << free.note;
  const double dp_free = (free.steady.y.p_em_Pa - free.steady.y.p_im_Pa) / 1e5;
  s.dp_egr_min_bar = dp_free + 0.15;  // the unconstrained optimum violates it
  ASSERT_LT(s.dp_egr_min_bar, s.dp_pump_max_bar);
  const auto r = g::calibrate_point(m, 1500, 40, s);
  ASSERT_TRUE(r.feasible) << r.note;
  const double dp = (r.steady.y.p_em_Pa - r.steady.y.p_im_Pa) / 1e5;
  // EGR is still used (the VGT closes instead), so the bound applies in full.
  EXPECT_GT(r.steady.y.x_egr, 0.1);
  ASSERT_GE(r.u(0), g::kEgrOpenPct);
  EXPECT_GE(dp, s.dp_egr_min_bar - 1e-3);
  // At least as good as the best lattice point that meets the bound strictly (valve closed or
  // dp >= dp_min: the phase-in only admits more points), written out independently.
  double best = -1e9;
  for (int a = 0; a <= 200; ++a)
    for (int b = 0; b <= 200; ++b) {
      g::PlantInputs in;
      in.n_e_rpm = 1500;
      in.u_delta_mg = 40;
      in.u_egr_pct = box_lo(s)(0) + (box_hi(s)(0) - box_lo(s)(0)) * a / 200.0;
      in.u_vgt_pct = box_lo(s)(1) + (box_hi(s)(1) - box_lo(s)(1)) * b / 200.0;
      const auto y = m.steady(in).y;
      const double dpy = (y.p_em_Pa - y.p_im_Pa) / 1e5;
      const bool ok = y.lambda_O >= s.lambda_target && dpy <= s.dp_pump_max_bar &&
                      y.x_egr <= s.x_egr_max && y.p_em_Pa / 1e5 <= s.p_em_max_bar &&
                      y.omega_t_rad_s <= s.omega_t_max_rad_s &&
                      (in.u_egr_pct == 0 || dpy >= s.dp_egr_min_bar);
      if (ok) best = std::max(best, objective(y, Eigen::Vector2d(in.u_egr_pct, in.u_vgt_pct), s));
    }
  EXPECT_GE(objective(r.steady.y, r.u, s), best - 2e-3);
  EXPECT_LT(objective(r.steady.y, r.u, s), objective(free.steady.y, free.u, s));
}

TEST(Calibration, KeepsTheMarginFromEveryStop) {
  const SyntheticSteady m;
  auto s = settings();
  const auto free = g::calibrate_point(m, 1500, 40, s);
  ASSERT_TRUE(free.feasible) << free.note;
  s.margin = {20, 20};
  // Without margins this point puts an actuator within 20 % of a stop; with them it may not.
  ASSERT_LT(g::stop_margin(free.u, s).minCoeff(), 20.0) << free.u.transpose();
  const auto r = g::calibrate_point(m, 1500, 40, s);
  ASSERT_TRUE(r.feasible) << r.note;
  EXPECT_FALSE(r.margin_forced) << r.note;
  EXPECT_GE(r.margin.minCoeff(), 20.0 - 1e-6) << r.u.transpose();
  EXPECT_EQ(r.margin, g::stop_margin(r.u, s));
  // The best the margined box allows, by the lattice written out above.
  EXPECT_GE(objective(r.steady.y, r.u, s), brute_force_best(m, 1500, 40, s) - 2e-3);
}

TEST(Calibration, NamesTheConstraintThatForcesASetPointNearAStop) {
  const SyntheticSteady m;
  auto s = settings();
  // High fuel: the smoke limit needs the VGT nearly closed (boost), so a margin of 30 % cannot
  // be kept, while the whole travel still meets every constraint.
  const auto free = g::calibrate_point(m, 1500, 190, s);
  ASSERT_TRUE(free.feasible) << free.note;
  s.margin = {30, 30};
  const auto r = g::calibrate_point(m, 1500, 190, s);
  ASSERT_TRUE(r.feasible) << r.note;
  ASSERT_TRUE(r.margin_forced) << r.u.transpose();
  EXPECT_LT(r.margin.minCoeff(), 30.0 - 1e-3);
  EXPECT_NE(r.note.find("smoke limit"), std::string::npos) << r.note;
  // The note says what was given up, not why an earlier attempt failed.
  EXPECT_EQ(r.note.find("no steady state"), std::string::npos) << r.note;
  EXPECT_TRUE(r.margin_error.empty());
  EXPECT_LE(r.max_violation, 1e-4);
}

TEST(Calibration, AMinimumMarginTheEngineCannotGiveIsAnError) {
  const SyntheticSteady m;
  auto s = settings();
  s.margin = {30, 30};
  s.margin_min = {30, 30};  // nothing may be relaxed
  const auto r = g::calibrate_point(m, 1500, 190, s);
  EXPECT_FALSE(r.feasible);
  EXPECT_NE(r.margin_error.find("margin_min_pct"), std::string::npos) << r.margin_error;
  EXPECT_NE(r.margin_error.find("smoke limit"), std::string::npos) << r.margin_error;
}

TEST(Calibration, SmoothnessPullsTowardsTheAnchorOnlyAsFarAsItIsCheap) {
  const SyntheticSteady m;
  auto s = settings();
  const auto free = g::calibrate_point(m, 1200, 120, s);
  ASSERT_TRUE(free.feasible);
  const Eigen::Vector2d anchor = free.u + Eigen::Vector2d(-20, 15);
  s.smooth_weight = 5;
  const auto pulled = g::calibrate_point(m, 1200, 120, s, nullptr, &anchor);
  ASSERT_TRUE(pulled.feasible);
  // Nearer the anchor than the free optimum, and never infeasible for it.
  EXPECT_LT((pulled.u - anchor).norm(), (free.u - anchor).norm() - 1.0);
  EXPECT_LE(pulled.max_violation, 1e-4);
  // The price is small: x_egr gives up less than the smoothness term saved.
  const Eigen::Array2d travel = (s.u_max - s.u_min).array();
  const double saved = s.smooth_weight * (((free.u - anchor).array() / travel).square().sum() -
                                          ((pulled.u - anchor).array() / travel).square().sum());
  EXPECT_LE(objective(free.steady.y, free.u, s) - objective(pulled.steady.y, pulled.u, s),
            saved + 1e-3);
}

TEST(Calibration, BoostBoundKeepsTheSetPointBelowTheMpcsLimit) {
  g::PlantOutputs y;
  y.p_im_Pa = 3.15e5;
  y.p_em_Pa = 3.4e5;
  y.lambda_O = 2;
  auto s = settings();
  EXPECT_EQ(g::calibration_constraints(y, 50, s)(6), -1.0);  // p_im_max_bar 0: off
  s.p_im_max_bar = 3.2;
  s.p_im_margin_bar = 0.1;
  EXPECT_NEAR(g::calibration_constraints(y, 50, s)(6), 0.05, 1e-12);  // 3.15 against 3.1
  // a point whose unconstrained optimum has the most boost: bounded, it stays below the limit
  const SyntheticSteady m;
  auto free_s = settings();
  const auto free = g::calibrate_point(m, 1500, 40, free_s);
  ASSERT_TRUE(free.feasible) << free.note;
  auto bounded = settings();
  bounded.p_im_margin_bar = 0.05;
  // the bound p_im <= p_im_max - margin 0.02 bar below the free optimum's boost
  bounded.p_im_max_bar = free.steady.y.p_im_Pa / 1e5 + 0.03;
  const auto r = g::calibrate_point(m, 1500, 40, bounded);
  ASSERT_TRUE(r.feasible) << r.note;
  EXPECT_LE(r.steady.y.p_im_Pa / 1e5, bounded.p_im_max_bar - bounded.p_im_margin_bar + 1e-3);
}

TEST(Calibration, TooLittleEgrToControlShutsTheValve) {
  const SyntheticSteady m;
  auto s = settings();
  const auto free = g::calibrate_point(m, 1500, 40, s);
  ASSERT_TRUE(free.feasible) << free.note;
  ASSERT_GT(free.u(0), 1.0) << "the test needs a point that uses EGR";
  // below the threshold: the valve is shut and the note says why
  s.x_egr_min = free.steady.y.x_egr + 0.01;
  const auto r = g::calibrate_point(m, 1500, 40, s);
  ASSERT_TRUE(r.feasible) << r.note;
  EXPECT_LT(r.u(0), 1e-6);
  EXPECT_NE(r.note.find("EGR shut"), std::string::npos) << r.note;
  EXPECT_NE(r.note.find("x_egr_min"), std::string::npos) << r.note;
  // above it: the calibration is the one without the rule
  s.x_egr_min = free.steady.y.x_egr - 0.01;
  const auto same = g::calibrate_point(m, 1500, 40, s);
  EXPECT_EQ(same.u, free.u);
}
