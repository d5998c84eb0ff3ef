// The tuning's full-load holds and the oscillation term of its cost (tools/sim/full_load_holds.hpp,
// tools/sim/tuning_cost.hpp).
#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "sim_test_support.hpp"
#include "tools/engine/engine_parameters.hpp"
#include "tools/sim/full_load_holds.hpp"
#include "tools/sim/limit_cycles.hpp"
#include "tools/sim/training.hpp"
#include "tools/sim/tuning_cost.hpp"

namespace s = empc::sim;
namespace g = empc::grids;

TEST(FullLoadHolds, HoldEverySpeedsFullLoadNodeWithReachableStepsLongEnoughToJudge) {
  const g::Grid& grid = s::test::real_grid();
  const s::Scenario sc = s::full_load_holds(grid, grid.dt_s);
  ASSERT_EQ(sc.r_offset.size(), sc.size());
  // the nodes held: every speed's highest feasible fuel, each for at least its five segments
  std::set<std::pair<double, double>> held;
  std::size_t run = 1;
  for (std::size_t k = 1; k <= sc.size(); ++k) {
    const bool same =
        k < sc.size() && sc.n_e_rpm[k] == sc.n_e_rpm[k - 1] && sc.fuel_mg[k] == sc.fuel_mg[k - 1];
    if (same) {
      ++run;
      continue;
    }
    if (static_cast<double>(run) * sc.dt_s >= 30 - 1e-9)
      held.insert({sc.n_e_rpm[k - 1], sc.fuel_mg[k - 1]});
    run = 1;
  }
  std::set<std::pair<double, double>> full_load;
  for (int i = 0; i < g::kSpeeds; ++i)
    for (int j = g::kFuels - 1; j >= 0; --j)
      if (grid.at(i, j).feasible) {
        full_load.insert({grid.at(i, j).n_e_rpm, grid.at(i, j).fuel_mg});
        break;
      }
  EXPECT_EQ(held, full_load);
  // a set-point offset is a step the node can reach (never more than the limit-cycle check's)
  // and holds for 6 s, of which the oscillation detector judges 2.5 s after its 3 s of stillness
  int steps = 0;
  for (std::size_t k = 1; k < sc.size(); ++k) {
    EXPECT_LE(std::abs(sc.r_offset[k][0]), 0.02 + 1e-12);
    EXPECT_LE(std::abs(sc.r_offset[k][1]), 0.01 + 1e-12);
    if (sc.r_offset[k] != sc.r_offset[k - 1] && sc.r_offset[k].norm() > 0) {
      ++steps;
      for (std::size_t q = k; q < k + 300 && q < sc.size(); ++q)
        ASSERT_EQ(sc.r_offset[q], sc.r_offset[k]) << "sample " << q;
    }
  }
  EXPECT_GE(steps, static_cast<int>(full_load.size()));
  const auto p =
      empc::engine::load_engine_parameters(empc::engine::default_engine_parameter_path());
  EXPECT_EQ(s::training_set({"fullload"}, grid, p, 1).front().size(), sc.size());
  EXPECT_EQ(s::training_set(s::default_training_names(), grid, p, 1).back().name, "fullload");
}

TEST(TuningCost, OscillationAfterSettlingCostsOneUnitPerLimitCycleThreshold) {
  s::RunMetrics m;
  m.seconds = 10;
  m.osc_egr_pct = 1.5;
  m.osc_vgt_pct = 0.25;
  EXPECT_NEAR(s::cost_terms(m).osc, 1.5 / s::kCostScaleOsc, 1e-12);  // the larger actuator
  EXPECT_NEAR(s::cost_terms(m).total(), 3, 1e-12);
  m.osc_egr_pct = NAN;  // the EGR never judged: the VGT's figure counts
  EXPECT_NEAR(s::cost_terms(m).osc, 0.5, 1e-12);
  m.osc_vgt_pct = NAN;  // the run never held still: nothing to charge
  EXPECT_EQ(s::cost_terms(m).osc, 0);
  EXPECT_FALSE(s::cost_terms(m).failed);
  // the unit is the limit-cycle check's threshold, so a node the check would flag costs > 1
  EXPECT_EQ(s::kCostScaleOsc, s::LimitCycleOptions{}.threshold_pct);
}
