// The ECU functions in the closed loop (grids::EcuSettings): the smoke limiter keeps lambda_O at
// its minimum on a tip-in and does nothing when off; the measurement filter's response and what
// it does to noise; the config section's errors name file and field.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "common/atomic_file.hpp"
#include "common/error.hpp"
#include "grids/grid_config.hpp"
#include "sim_test_support.hpp"
#include "tests/support/config_rejects.hpp"
#include "tools/engine/engine_model.hpp"
#include "tools/engine/engine_plant.hpp"
#include "tools/sim/closed_loop.hpp"
#include "tools/sim/measurement_filter.hpp"
#include "tools/sim/metrics.hpp"
#include "tools/sim/smoke_limiter.hpp"

namespace fs = std::filesystem;
namespace s = empc::sim;

namespace {

constexpr double kDt = 0.02;
// The limiter sets this sample's fuel from the last sample's lambda_O; within the 20 ms the
// charge's oxygen can still fall a little (EGR of the richer exhaust arriving), so lambda_O may
// end a sample this far below the limiter's value. Far below the smoke limit's own margin.
constexpr double kLimiterLag = 0.02;

// A hard fuel tip-in at 1000 rpm, 40 -> 200 mg at 2 s (as the WHTC has them), 8 s.
s::Scenario tip_in(const empc::grids::Grid& grid) {
  s::Scenario sc;
  sc.name = "tip-in";
  sc.dt_s = grid.dt_s;
  for (int k = 0; k < 400; ++k) {
    sc.n_e_rpm.push_back(1000);
    sc.fuel_mg.push_back(k < 100 ? 40 : 200);
  }
  return sc;
}

s::Trace run_fb(const s::Scenario& sc, const s::LoopOptions& lo) {
  const empc::grids::Grid& grid = s::test::real_grid();
  static const s::OnlineGrid online = s::build_online_grid(grid);
  auto plant = empc::engine::EnginePlant::from_file();
  auto ctrl = s::make_online_controller(online, s::Impl::Online);
  return s::run_closed_loop(grid, *plant, *ctrl, s::Scheme::Fb, sc, lo);
}

}  // namespace

TEST(SmokeLimiter, KeepsLambdaAtItsMinimumOnATipInAndIsInactiveWhenOff) {
  const empc::grids::Grid& grid = s::test::real_grid();
  const s::Scenario sc = tip_in(grid);
  const double lambda_min = 1.25;
  s::LoopOptions on;
  empc::grids::EcuSettings ecu;
  ecu.smoke_limiter.enabled = true;
  ecu.smoke_limiter.lambda_min = lambda_min;
  s::set_ecu(on, ecu);
  on.torque_per_mg = empc::engine::indicated_torque_per_mg(
      empc::engine::EnginePlant::from_file()->model().parameters());
  s::LoopOptions off = on;
  ecu.smoke_limiter.enabled = false;
  s::set_ecu(off, ecu);

  const s::Trace limited = run_fb(sc, on), free = run_fb(sc, off);
  // off: the demand reaches the engine, and this tip-in does smoke
  double lowest_free = INFINITY;
  for (std::size_t k = 0; k < free.rows.size(); ++k) {
    ASSERT_EQ(free.rows[k].u_delta_mg, sc.fuel_mg[k]) << "sample " << k;
    ASSERT_TRUE(std::isnan(free.rows[k].u_delta_demand_mg));
    lowest_free = std::min(lowest_free, free.rows[k].lambda_O);
  }
  EXPECT_LT(lowest_free, 1.2) << "the tip-in must smoke without the limiter";
  const s::RunMetrics m_free = s::run_metrics(free, s::EngineLimits{}, kDt);
  EXPECT_EQ(m_free.fuel_limited_s, 0);
  EXPECT_GT(m_free.smoke_s, 0);

  // on: lambda_O at or above the limiter's value, never more fuel than demanded
  for (const s::TraceRow& r : limited.rows) {
    ASSERT_LE(r.u_delta_mg, r.u_delta_demand_mg);
    ASSERT_GE(r.lambda_O, lambda_min - kLimiterLag) << "t = " << r.t_s;
  }
  const s::RunMetrics m = s::run_metrics(limited, s::EngineLimits{}, kDt);
  EXPECT_EQ(m.smoke_s, 0);
  EXPECT_GT(m.fuel_limited_s, 0.1);
  EXPECT_GT(m.fuel_deficit_pct, 0);
  EXPECT_GT(m.torque_withheld_max_Nm, 10) << "a hard tip-in: a driver notices the torque";
  EXPECT_GT(m.work_withheld_pct, 0);
  // the limiter lets the fuel in as the turbo spools up (at 1000 rpm 200 mg is beyond the
  // smoke-limited full load: the fuel stays limited, at the most the charge burns at lambda_min)
  EXPECT_GT(limited.rows.back().u_delta_mg, limited.rows[100].u_delta_mg + 20);
  EXPECT_NEAR(limited.rows.back().lambda_O, lambda_min, kLimiterLag);
}

TEST(SmokeLimiter, EstimatesTheChargeAcrossAFuelCutAndFollowsAFallingCharge) {
  empc::grids::PlantOutputs y;
  y.p_im_Pa = 1.5e5;
  y.lambda_O = 2.5;  // 100 mg at lambda 2.5: the charge burns 250 mg at lambda 1
  s::SmokeLimiter lim(1.25);
  EXPECT_DOUBLE_EQ(lim.fuel(300, 100, y, 1000), 200);  // 250 / 1.25
  EXPECT_DOUBLE_EQ(lim.fuel(150, 100, y, 1000), 150);  // below the limit: the demand
  // a fuel cut (the model reads lambda_max): the charge by speed-density, p_im down a fifth
  y.lambda_O = 100;
  y.p_im_Pa = 1.2e5;
  EXPECT_DOUBLE_EQ(lim.fuel(300, 0, y, 1000), 160);
  // fuelled again, the charge falling 250 -> 200 mg: one more step down the slope
  y.lambda_O = 2.0;
  EXPECT_DOUBLE_EQ(lim.fuel(300, 100, y, 1000), 200 / 1.25);  // no slope across the cut
  y.lambda_O = 1.5;
  EXPECT_DOUBLE_EQ(lim.fuel(300, 100, y, 1000), (150 - 50) / 1.25);
  // off: the demand, whatever the charge
  s::SmokeLimiter off(0);
  EXPECT_FALSE(off.on());
  EXPECT_DOUBLE_EQ(off.fuel(300, 100, y, 1000), 300);
}

TEST(MeasurementFilter, FirstOrderResponseStartsAtTheFirstMeasurementAndZeroPassesThrough) {
  s::MeasurementFilter f({0.1, 0.0}, kDt);
  EXPECT_TRUE(f.active());
  EXPECT_EQ(f.step({1.5, 0.2}), Eigen::Vector2d(1.5, 0.2));  // no start transient
  const double a = 1 - std::exp(-kDt / 0.1);
  const Eigen::Vector2d y = f.step({2.5, 0.1});
  EXPECT_NEAR(y[0], 1.5 + a, 1e-15);
  EXPECT_EQ(y[1], 0.1);  // tau 0: the measurement as it is
  // after 5 tau the step has settled to within exp(-5)
  Eigen::Vector2d z = y;
  for (int k = 1; k < 25; ++k) z = f.step({2.5, 0.1});
  EXPECT_NEAR(z[0], 2.5 - std::exp(-5.0), 1e-12);
  EXPECT_FALSE(s::MeasurementFilter({0, 0}, kDt).active());
}

TEST(MeasurementFilter, TakesMeasurementNoiseOffTheActuators) {
  // Held at 1500 rpm, 100 mg for 8 s with the study's noise (0.01 bar, 0.005): the FB MPC passes
  // the noise to the actuators; behind a 0.1 s filter the travel is a fraction of it.
  const s::Scenario sc = s::node_scenario(1500, 100, 8, {}, kDt);
  s::LoopOptions raw;
  raw.noise_sd = Eigen::Vector2d(0.01, 0.005);
  s::LoopOptions filtered = raw;
  filtered.filter = {0.1, 0.1};
  const s::RunMetrics a = s::run_metrics(run_fb(sc, raw), s::EngineLimits{}, kDt);
  const s::RunMetrics b = s::run_metrics(run_fb(sc, filtered), s::EngineLimits{}, kDt);
  EXPECT_LT(b.travel_vgt_pct, 0.5 * a.travel_vgt_pct);
  EXPECT_LT(b.travel_egr_pct, 0.5 * a.travel_egr_pct);
}

TEST(SmokeLimiter, ConfigSectionIsReadAndBadValuesNameFileAndField) {
  const fs::path shipped = fs::path(EMPC_SOURCE_DIR) / "data" / "config" / "grid.json";
  const empc::grids::GridConfig c = empc::grids::load_grid_config(shipped);
  EXPECT_GE(c.ecu.smoke_limiter.lambda_min, c.limits.lambda_min);
  const nlohmann::json j = nlohmann::json::parse(empc::read_file(shipped));
  const fs::path bad = empc::test::config_file("ecu_config");
  const auto expect_error = [&](const nlohmann::json& cfg, const std::string& field) {
    empc::test::expect_config_rejected(cfg, field, bad);
  };
  nlohmann::json below = j;
  below["ecu"]["smoke_limiter"]["lambda_min"] = 1.1;  // below limits.lambda_min: it would smoke
  expect_error(below, "lambda_min");
  nlohmann::json missing = j;
  missing["ecu"]["smoke_limiter"].erase("enabled");
  expect_error(missing, "enabled");
  nlohmann::json not_bool = j;
  not_bool["ecu"]["smoke_limiter"]["enabled"] = "yes";
  expect_error(not_bool, "enabled");
  nlohmann::json negative = j;
  negative["ecu"]["measurement_filter"]["tau_x_egr_s"] = -0.05;
  expect_error(negative, "tau_x_egr_s");
  nlohmann::json slow = j;
  slow["ecu"]["measurement_filter"]["tau_p_im_s"] = 5.0;
  expect_error(slow, "tau_p_im_s");
  nlohmann::json no_section = j;
  no_section.erase("ecu");
  expect_error(no_section, "ecu");
  fs::remove(bad);
}
