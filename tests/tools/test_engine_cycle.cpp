#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "engine_test_support.hpp"
#include "tools/engine/engine_steady.hpp"
#include "tools/engine/full_load.hpp"
#include "tools/engine/open_loop.hpp"
#include "tools/engine/whtc.hpp"

using namespace empc::engine;

namespace {

// The full-load curve, GTR 4 speeds and the de-normalised WHTC, computed once for the suite.
struct Shared {
  FullLoadCurve curve;
  Gtr4Speeds g;
  TorqueMap map;
  NormalisedCycle norm;
  DriveCycle cycle;
  Shared()
      : curve(compute_full_load(test_support::shipped())),
        g(gtr4_speeds(curve)),
        map(test_support::shipped(), curve),
        norm(load_normalised_cycle(default_whtc_path())),
        cycle(denormalise(norm, curve, g, map)) {}
};

const Shared& shared() {
  static const Shared s;
  return s;
}

}  // namespace

TEST(FullLoad, EveryPointIsFeasibleAndLocallyOptimal) {
  const EngineParameters& p = test_support::shipped();
  const EngineSteadyState ss(p);
  for (const FullLoadPoint& pt : shared().curve.points()) {
    ASSERT_TRUE(pt.converged) << pt.n_rpm;
    EXPECT_GE(pt.lambda, 1.2 - 1e-9) << pt.n_rpm;
    EXPECT_LE(pt.u_delta_mg, 250 + 1e-9);
    EXPECT_GT(pt.M_e_Nm, 500);
    EXPECT_NEAR(pt.P_kW, pt.M_e_Nm * pt.n_rpm * std::numbers::pi / 30 / 1000, 1e-9);
    if (static_cast<int>(pt.n_rpm) % 300 != 0) continue;  // the probe below is the slow part
    // Independent check: no feasible neighbour in the actuator positions does better.
    for (double dv : {-2.0, 2.0})
      for (double de : {0.0, 5.0}) {
        const double vgt = std::clamp(pt.u_vgt_pct + dv, 20.0, 100.0);
        const double egr = std::clamp(pt.u_egr_pct + de, 0.0, 100.0);
        const SteadyResult r = ss.solve({pt.n_rpm, pt.u_delta_mg, egr, vgt});
        if (!r.converged || r.s.lambda_air_fresh < 1.2) continue;
        EXPECT_LE(r.s.M_e, pt.M_e_Nm + 0.5) << pt.n_rpm << " rpm, vgt " << vgt << " egr " << egr;
      }
  }
}

TEST(FullLoad, Gtr4SpeedsFollowTheirDefinitions) {
  const Shared& s = shared();
  const Gtr4Speeds& g = s.g;
  EXPECT_EQ(g.n_idle, 600);
  EXPECT_LT(g.n_idle, g.n_lo);
  EXPECT_LT(g.n_lo, g.n_pref);
  EXPECT_LT(g.n_pref, g.n_hi);
  EXPECT_LE(g.n_hi, g.n_95h);
  EXPECT_LE(g.n_95h, 2000);
  // n_lo: lowest speed at 55 % of the maximum power.
  EXPECT_NEAR(s.curve.power_kW_at(g.n_lo), 0.55 * g.P_max_kW, 1e-3 * g.P_max_kW);
  for (double n = 500; n < g.n_lo - 1; n += 5) EXPECT_LT(s.curve.power_kW_at(n), 0.55 * g.P_max_kW);
  // n_hi: highest at 70 %; where the power is still above it at 2000 rpm, the top is reported.
  if (g.n_hi < 2000)
    EXPECT_NEAR(s.curve.power_kW_at(g.n_hi), 0.7 * g.P_max_kW, 1e-3 * g.P_max_kW);
  else
    EXPECT_GE(s.curve.power_kW_at(2000), 0.7 * g.P_max_kW);
  // n_pref: 51 % of the torque integral from n_idle to n_95h (fine midpoint rule here).
  auto integral = [&](double a, double b) {
    const int k = 20000;
    double sum = 0;
    for (int i = 0; i < k; ++i) sum += s.curve.torque_at(a + (i + 0.5) * (b - a) / k);
    return sum * (b - a) / k;
  };
  EXPECT_NEAR(integral(g.n_idle, g.n_pref) / integral(g.n_idle, g.n_95h), 0.51, 1e-4);
}

TEST(Whtc, DenormalisationFollowsGtr4) {
  const Shared& s = shared();
  const DriveCycle& c = s.cycle;
  ASSERT_EQ(c.size(), 90000u);  // 1800 s at 20 ms
  const Gtr4Speeds& g = s.g;
  const double factor = (0.45 * g.n_lo + 0.45 * g.n_pref + 0.1 * g.n_hi - g.n_idle) * 2.0327;
  long motoring = 0;
  for (std::size_t k = 0; k < c.size(); ++k) {
    ASSERT_GE(c.n_e_rpm[k], 500);
    ASSERT_LE(c.n_e_rpm[k], 2000);
    ASSERT_GE(c.u_delta_mg[k], 0);
    ASSERT_LE(c.u_delta_mg[k], 250);
    if (c.motoring[k]) {
      ++motoring;
      EXPECT_EQ(c.u_delta_mg[k], 0);
    }
    // On the 1 Hz rows (every 50th sample) the values are the cycle's, de-normalised.
    if (k % 50 == 0) {
      const std::size_t row = k / 50;
      const double n = s.norm.speed_pct[row] / 100 * factor + g.n_idle;
      EXPECT_NEAR(c.n_e_rpm[k], std::clamp(n, 500.0, 2000.0), 1e-9);
      if (!s.norm.motoring[row]) {
        EXPECT_NEAR(c.torque_Nm[k], s.norm.torque_pct[row] / 100 * s.curve.torque_at(c.n_e_rpm[k]),
                    1e-9);
      }
    }
  }
  // 401 of the 1800 rows are motoring; each covers about 50 samples.
  EXPECT_NEAR(static_cast<double>(motoring), 401 * 50, 1000);
}

TEST(Whtc, FuelInvertsTheSteadyTorque) {
  const Shared& s = shared();
  const EngineSteadyState ss(test_support::shipped());
  // Against the steady-state model itself (not the map) at a few non-motoring instants.
  int checked = 0;
  for (std::size_t k = 1234; k < s.cycle.size() && checked < 6; k += 13457) {
    if (s.cycle.motoring[k] || s.cycle.u_delta_mg[k] <= 1) continue;
    const double n = s.cycle.n_e_rpm[k];
    const SteadyResult r = ss.solve({n, s.cycle.u_delta_mg[k], s.map.u_egr(n), s.map.u_vgt(n)});
    ASSERT_TRUE(r.converged);
    EXPECT_NEAR(r.s.M_e, s.cycle.torque_Nm[k], 0.01 * s.curve.torque_at(n)) << "sample " << k;
    ++checked;
  }
  EXPECT_GE(checked, 3);
}

// The open-loop run over the whole cycle keeps every state finite and physical.
TEST(Whtc, OpenLoopRunStaysFiniteAndInRange) {
  EnginePlant plant(test_support::shipped());
  const OpenLoopResult r = run_open_loop(plant, shared().cycle);
  EXPECT_EQ(r.samples, 90000);
  EXPECT_TRUE(r.all_finite);
  EXPECT_EQ(check_physical(r, test_support::shipped()), "");
  EXPECT_GT(r.rhs_evaluations, r.samples);
  // Open loop with the map's actuators, the torque follows the demand up to the turbo lag.
  EXPECT_LT(r.torque_rms_error_Nm, 100);
}
