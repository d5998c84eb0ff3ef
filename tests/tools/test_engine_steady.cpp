#include <gtest/gtest.h>

#include <cmath>

#include "engine_test_support.hpp"
#include "tools/engine/engine_integrator.hpp"
#include "tools/engine/engine_plant.hpp"
#include "tools/engine/engine_steady.hpp"

using namespace empc::engine;
using empc::grids::PlantInputs;

// A grid over the operating range, three actuator settings each: every equilibrium converges,
// balances mass within 1e-9 relative, and is an equilibrium of the integrated dynamics (a second
// of simulation from it moves nothing) - the simulation is the independent check of the Newton
// residuals.
TEST(EngineSteadyState, ConvergesOnAGridOfOperatingPoints) {
  const EngineParameters& p = test_support::shipped();
  const EngineSteadyState ss(p);
  const EngineModel model(p);
  int points = 0;
  for (double n : {500.0, 800.0, 1100.0, 1400.0, 1700.0, 2000.0})
    for (double f : {5.0, 40.0, 90.0, 150.0})
      for (auto [egr, vgt] : {std::pair{0.0, 60.0}, {40.0, 35.0}, {80.0, 80.0}}) {
        const PlantInputs u{n, f, egr, vgt};
        const SteadyResult r = ss.solve(u);
        ++points;
        ASSERT_TRUE(r.converged) << n << " rpm " << f << " mg " << egr << "/" << vgt;
        EXPECT_LE(r.mass_balance_intake, 1e-9);
        EXPECT_LE(r.mass_balance_exhaust, 1e-9);
        // Physically sensible.
        EXPECT_GT(r.s.p_im, 0.9 * p.p_amb);
        EXPECT_GT(r.s.p_em, p.p_amb);
        EXPECT_GE(r.s.x_egr, 0);
        EXPECT_LE(r.s.x_egr, 0.9);
        EXPECT_GT(r.s.omega_t, 100);

        State x = r.x;
        Integrator integ({1e-10, 1e-10});  // tight: the check must not see its own error
        integ.integrate(model, {n, f, egr, vgt}, x, 0, 1.0);
        for (int i = 0; i < kStates; ++i)
          EXPECT_NEAR(x[i], r.x[i], 1e-7 * std::abs(r.x[i]) + 1e-9)
              << "state " << i << " at " << n << " rpm " << f << " mg " << egr << "/" << vgt;
      }
  EXPECT_EQ(points, 72);
}

// At the published point the steady state sits where MODEL.md's physics put it: boost above
// ambient, exhaust above intake (so EGR flows), lambda above the smoke limit.
TEST(EngineSteadyState, PublishedPointIsPhysical) {
  const EngineSteadyState ss(test_support::shipped());
  const auto s = ss.steady({1500, 110, 80, 75});
  ASSERT_TRUE(s.converged);
  EXPECT_GT(s.y.p_im_Pa, 1.2e5);
  EXPECT_GT(s.y.p_em_Pa, s.y.p_im_Pa);
  EXPECT_GT(s.y.W_egr_kg_s, 0);
  EXPECT_GT(s.y.lambda_O, 1.2);
  EXPECT_GT(s.y.M_e_Nm, 0);
  // Warm start from a neighbour gives the same equilibrium.
  const SteadyResult a = ss.solve({1500, 110, 80, 70});
  const SteadyResult b = ss.solve({1500, 110, 80, 75}, a.x);
  EXPECT_NEAR(b.s.p_im, s.y.p_im_Pa, 1e-6);
  EXPECT_NEAR(b.s.W_c, s.y.W_c_kg_s, 1e-12);
}

TEST(EngineSteadyState, PlantResetStartsAtTheEquilibrium) {
  EnginePlant plant(test_support::shipped());
  const PlantInputs u{900, 60, 30, 45};
  plant.reset(u);
  const auto y0 = plant.outputs();
  for (int k = 0; k < 50; ++k) plant.step(u, 0.02);
  const auto y1 = plant.outputs();
  EXPECT_NEAR(y1.p_im_Pa, y0.p_im_Pa, 1e-6 * y0.p_im_Pa);
  EXPECT_NEAR(y1.x_egr, y0.x_egr, 1e-7);
  EXPECT_NEAR(y1.omega_t_rad_s, y0.omega_t_rad_s, 1e-6 * y0.omega_t_rad_s);
}
