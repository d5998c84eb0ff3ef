// The x_egr set-point's smoke guard (tools/sim/egr_smoke_guard.hpp): its scale, its rate limit,
// its config section, and the closed loop it sits in (the controller gets the lowered set-point,
// the errors are measured against the map's).
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "common/atomic_file.hpp"
#include "common/error.hpp"
#include "grids/grid_config.hpp"
#include "sim_test_support.hpp"
#include "tests/support/config_rejects.hpp"
#include "tools/engine/engine_plant.hpp"
#include "tools/sim/closed_loop.hpp"
#include "tools/sim/egr_smoke_guard.hpp"
#include "tools/sim/metrics.hpp"

namespace fs = std::filesystem;
namespace s = empc::sim;
using empc::grids::EgrSmokeGuardSettings;

namespace {

EgrSmokeGuardSettings enabled_guard() {
  EgrSmokeGuardSettings g;
  g.enabled = true;
  g.lambda_full = 1.4;
  g.lambda_zero = 1.2;
  g.recover_per_s = 1.0;
  return g;
}

constexpr double kDt = 0.02;

}  // namespace

TEST(EgrSmokeGuard, ScaleIsLinearInTheBandAndOneWhenDisabled) {
  s::EgrSmokeGuard g(enabled_guard(), kDt);
  EXPECT_DOUBLE_EQ(g.step(2.0), 1.0);
  EXPECT_NEAR(g.step(1.3), 0.5, 1e-12);  // falls at once
  EXPECT_DOUBLE_EQ(g.step(1.1), 0.0);
  EXPECT_DOUBLE_EQ(g.step(NAN), kDt * 1.0);  // no estimate: recovers, rate-limited
  EgrSmokeGuardSettings off = enabled_guard();
  off.enabled = false;
  s::EgrSmokeGuard d(off, kDt);
  EXPECT_DOUBLE_EQ(d.step(0.8), 1.0);
}

TEST(EgrSmokeGuard, RisesAtMostTheRecoveryRate) {
  EgrSmokeGuardSettings set = enabled_guard();
  set.recover_per_s = 0.5;
  s::EgrSmokeGuard g(set, kDt);
  g.step(1.0);
  ASSERT_DOUBLE_EQ(g.scale(), 0.0);
  // lambda back well above the band: the scale climbs 0.01 per sample, reaching 1 after 2 s
  for (int k = 1; k <= 100; ++k) {
    g.step(3.0);
    EXPECT_NEAR(g.scale(), std::min(1.0, 0.01 * k), 1e-12) << "sample " << k;
  }
}

TEST(EgrSmokeGuard, ExpectedLambdaScalesByTheFuelAndKeepsTheMeasurementAfterACut) {
  EXPECT_DOUBLE_EQ(s::expected_lambda(1.5, 100, 150), 1.0);
  EXPECT_DOUBLE_EQ(s::expected_lambda(1.5, 0, 150), 1.5);   // after a fuel cut
  EXPECT_DOUBLE_EQ(s::expected_lambda(100, 50, 0), 100.0);  // a cut itself
}

TEST(EgrSmokeGuard, ConfigSectionIsReadAndBadValuesNameFileAndField) {
  const fs::path shipped = fs::path(EMPC_SOURCE_DIR) / "data" / "config" / "grid.json";
  const empc::grids::GridConfig c = empc::grids::load_grid_config(shipped);
  EXPECT_GT(c.setpoint.egr_smoke_guard.lambda_full, c.setpoint.egr_smoke_guard.lambda_zero);
  nlohmann::json j = nlohmann::json::parse(empc::read_file(shipped));
  const fs::path bad = empc::test::config_file("guard_config");
  const auto expect_error = [&](const nlohmann::json& cfg, const std::string& field) {
    empc::test::expect_config_rejected(cfg, field, bad);
  };
  nlohmann::json inverted = j;
  inverted["setpoint"]["egr_smoke_guard"]["lambda_full"] = 1.1;  // below lambda_zero
  expect_error(inverted, "lambda_full");
  nlohmann::json missing = j;
  missing["setpoint"]["egr_smoke_guard"].erase("recover_per_s");
  expect_error(missing, "recover_per_s");
  nlohmann::json not_bool = j;
  not_bool["setpoint"]["egr_smoke_guard"]["enabled"] = 1;
  expect_error(not_bool, "enabled");
  fs::remove(bad);
}

TEST(EgrSmokeGuard, ClosedLoopGivesTheControllerTheLoweredSetPointAndMeasuresTheMapsOne) {
  // A hard fuel tip-in at 1000 rpm, 40 -> 200 mg at 2 s (as the WHTC has them): the charge lags
  // the fuel, so the expected lambda_O drops into the band and the guard lowers r_x_egr, and the
  // FB MPC closes the EGR valve earlier. (It opens the VGT too, which costs boost: the smoke time
  // of a single tip-in is not what the guard improves; docs/tuning.md has the WHTC's.)
  const empc::grids::Grid& grid = s::test::real_grid();
  const s::OnlineGrid online = s::build_online_grid(grid);
  s::Scenario sc;
  sc.name = "tip-in";
  sc.dt_s = grid.dt_s;
  for (int k = 0; k < 400; ++k) {
    sc.n_e_rpm.push_back(1000);
    sc.fuel_mg.push_back(k < 100 ? 40 : 200);
  }
  const auto run = [&](bool on) {
    auto plant = empc::engine::EnginePlant::from_file();
    auto ctrl = s::make_online_controller(online, s::Impl::Online);
    s::LoopOptions lo;
    lo.egr_guard = enabled_guard();
    lo.egr_guard.enabled = on;
    return s::run_closed_loop(grid, *plant, *ctrl, s::Scheme::Fb, sc, lo);
  };
  const s::Trace off = run(false), on = run(true);
  for (const s::TraceRow& r : off.rows) ASSERT_DOUBLE_EQ(r.r_x_egr_applied, r.r_x_egr);
  double lowest_scale = 1;
  for (const s::TraceRow& r : on.rows) {
    ASSERT_LE(r.r_x_egr_applied, r.r_x_egr + 1e-15);
    if (r.r_x_egr > 0) lowest_scale = std::min(lowest_scale, r.r_x_egr_applied / r.r_x_egr);
  }
  EXPECT_LT(lowest_scale, 0.9) << "the tip-in must bring lambda_O into the guard's band";
  const s::RunMetrics m_off = s::run_metrics(off, s::EngineLimits{}, sc.dt_s);
  const s::RunMetrics m_on = s::run_metrics(on, s::EngineLimits{}, sc.dt_s);
  EXPECT_GT(m_on.egr_guard_s, 0);
  EXPECT_EQ(m_off.egr_guard_s, 0);
  EXPECT_DOUBLE_EQ(m_off.e_x_egr_applied, m_off.e_x_egr);
  // the EGR valve over the second after the tip-in is more closed with the guard, and 2 s after
  // it x_egr is lower by 15 % at least (the tuned EGR rate weight, docs/tuning.md, moves the
  // valve gently: 3 % less opening in that second, 0.065 against 0.085 of x_egr after 2 s)
  double egr_on = 0, egr_off = 0;
  for (std::size_t k = 100; k < 150; ++k) {
    egr_on += on.rows[k].u_egr_pct;
    egr_off += off.rows[k].u_egr_pct;
  }
  EXPECT_LT(egr_on, egr_off);
  EXPECT_LT(on.rows[200].x_egr, 0.85 * off.rows[200].x_egr);
}

TEST(SimStudyCycle, AUserCycleRunsAndABadOneNamesTheFileAndTheColumn) {
  // tests/tools/data/tipins_cycle.csv: 40 s with two tip-ins and a motoring stretch
  const fs::path cycle =
      fs::path(EMPC_SOURCE_DIR) / "tests" / "tools" / "data" / "tipins_cycle.csv";
  const fs::path dir =
      fs::temp_directory_path() / ("empc_test_guard_cycle_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string grid = "'" + s::test::real_grid_file().string() + "'";
  const auto r =
      s::test::run_empc("study --impl online --grid " + grid + " --cycle '" + cycle.string() +
                        "' -o '" + dir.string() + "' --no-plot --quiet --json --egr-guard on");
  ASSERT_EQ(r.code, 0) << r.out;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j.at("schemes").size(), 3u);
  EXPECT_NEAR(j.at("schemes")[0].at("seconds").get<double>(), 40, 1.0);
  EXPECT_TRUE(j.at("egr_guard").at("enabled").get<bool>());
  // a torque above 100 % in row 7 (line 8 of the file)
  std::string text = empc::read_file(cycle);
  const std::size_t at = text.find("\n7,40,85,0");
  ASSERT_NE(at, std::string::npos);
  text.replace(at, 10, "\n7,40,185,0");
  const fs::path bad = dir / "bad_cycle.csv";
  empc::write_file_atomic(bad, text);
  const auto e =
      s::test::run_empc("study --impl online --grid " + grid + " --cycle '" + bad.string() +
                            "' -o '" + dir.string() + "' --no-plot --quiet",
                        true);
  EXPECT_NE(e.code, 0);
  EXPECT_NE(e.out.find(bad.string()), std::string::npos) << e.out;
  EXPECT_NE(e.out.find("line 8"), std::string::npos) << e.out;
  EXPECT_NE(e.out.find("torque_norm_percent"), std::string::npos) << e.out;
  // a cycle for another scenario is a usage error
  const auto u =
      s::test::run_empc("study --impl online --scenario steps --grid " + grid + " --cycle '" +
                            cycle.string() + "' -o '" + dir.string() + "' --quiet",
                        true);
  EXPECT_EQ(u.code, 2) << u.out;
  fs::remove_all(dir);
}
