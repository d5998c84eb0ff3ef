// `empc grid show` and `empc grid plot` on a grid built from the linear test plant, through the
// real binary.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "common/atomic_file.hpp"
#include "grids/grid_build.hpp"
#include "test_plants.hpp"
#include "tests/support/run_command.hpp"

namespace g = empc::grids;

namespace {

using empc::test::CommandResult;

CommandResult run_empc(const std::string& args) {
  const std::string cmd = std::string(EMPC_BINARY) + " " + args + " 2>/dev/null";
  return empc::test::run_command(cmd);
}

const std::filesystem::path& grid_file() {
  static const std::filesystem::path path = [] {
    g::GridConfig c =
        g::load_grid_config(std::filesystem::path(EMPC_SOURCE_DIR) / "data/config/grid.json");
    c.excitation.train_s = 6;
    c.excitation.valid_s = 4;
    c.excitation.hold_max_s = 1.0;  // short records: short holds, so every channel moves
    c.full_load_n_e_rpm = {500, 1000, 2000};
    c.full_load_fuel_mg = {130, 250, 250};
    empc::grids::test::LinearTestPlant plant;
    g::BuildOptions o;
    o.quiet = true;
    const auto p = std::filesystem::temp_directory_path() / "empc_test_cmd_grid.json";
    g::save_grid(g::build_grid(c, plant, plant, o), p);
    return p;
  }();
  return path;
}

}  // namespace

TEST(CmdGrid, ShowJsonListsEveryPointWithItsFits) {
  const CommandResult r = run_empc("grid show " + grid_file().string() + " --json");
  ASSERT_EQ(r.code, 0);
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j.at("points").size(), 99u);
  int feasible = 0;
  for (const auto& p : j.at("points")) {
    for (const char* key : {"n_e_rpm", "fuel_mg", "feasible", "fit_free_p_im", "fit_free_x_egr",
                            "fit_onestep_p_im", "fit_onestep_x_egr"})
      ASSERT_TRUE(p.contains(key)) << key;
    if (p.at("feasible").get<bool>()) {
      ++feasible;
      EXPECT_GT(p.at("fit_free_p_im").get<double>(), 99.9);
    }
  }
  EXPECT_EQ(j.at("summary").at("feasible_points").get<int>(), feasible);
  EXPECT_TRUE(j.at("summary").at("goal_met").get<bool>());
  EXPECT_EQ(j.at("points")[0].at("n_e_rpm").get<double>(), 500.0);
  EXPECT_EQ(j.at("points")[1].at("fuel_mg").get<double>(), 34.0);  // row-major, speed first
}

TEST(CmdGrid, ShowJsonReportsMarginsAndTheLargestNeighbourJumps) {
  const CommandResult r = run_empc("grid show " + grid_file().string() + " --json");
  ASSERT_EQ(r.code, 0);
  const auto j = nlohmann::json::parse(r.out);
  const auto& pts = j.at("points");
  const auto& cal = j.at("calibration");
  const double wanted[2] = {cal.at("margin_pct")[0], cal.at("margin_pct")[1]};
  const auto u = [&](int k, int c) {
    return pts[static_cast<std::size_t>(k)].at("u_ss")[c].get<double>();
  };
  const auto x = [&](int k, int c) {
    return pts[static_cast<std::size_t>(k)].at("x_ss")[c].get<double>();
  };
  const auto feasible = [&](int k) {
    return pts[static_cast<std::size_t>(k)].at("feasible").get<bool>();
  };
  // The actuator limits of the shipped config, which the test grid is built with.
  const double u_min[2] = {0, 20}, u_max[2] = {80, 100};
  int below = 0;
  for (int k = 0; k < 99; ++k) {
    if (!feasible(k)) continue;
    const auto& p = pts[static_cast<std::size_t>(k)];
    bool short_of = false;
    for (int c = 0; c < 2; ++c) {
      const double m = std::min(u(k, c) - u_min[c], u_max[c] - u(k, c));
      EXPECT_NEAR(p.at("margin_pct")[c].get<double>(), m, 1e-9);
      short_of = short_of || m < wanted[c] - 1e-3;
    }
    EXPECT_EQ(p.at("below_margin").get<bool>(), short_of);
    // A point nearer a stop than wanted says why.
    if (short_of) {
      ++below;
      EXPECT_FALSE(p.at("calibration_note").get<std::string>().empty()) << k;
    }
  }
  EXPECT_EQ(cal.at("points_below_margin").get<int>(), below);
  // The largest jumps, recomputed over every pair of feasible neighbours.
  double ju[2] = {0, 0}, jr[2] = {0, 0};
  for (int k = 0; k < 99; ++k)
    for (int l : {k + 1, k + 11}) {
      if (l >= 99 || (l == k + 1 && l % 11 == 0) || !feasible(k) || !feasible(l)) continue;
      for (int c = 0; c < 2; ++c) {
        ju[c] = std::max(ju[c], std::abs(u(k, c) - u(l, c)));
        jr[c] = std::max(jr[c], std::abs(x(k, c) - x(l, c)));
      }
    }
  EXPECT_NEAR(cal.at("max_jump_u_ss").at("u_egr").at("size").get<double>(), ju[0], 1e-12);
  EXPECT_NEAR(cal.at("max_jump_u_ss").at("u_vgt").at("size").get<double>(), ju[1], 1e-12);
  EXPECT_NEAR(cal.at("max_jump_r").at("p_im").at("size").get<double>(), jr[0], 1e-12);
  EXPECT_NEAR(cal.at("max_jump_r").at("x_egr").at("size").get<double>(), jr[1], 1e-12);
}

TEST(CmdGrid, ShowFailsCleanlyOnABrokenFile) {
  const auto bad = std::filesystem::temp_directory_path() / "empc_test_cmd_grid_bad.json";
  auto doc = nlohmann::json::parse(empc::read_file(grid_file()));
  doc["points"].erase(0);
  empc::write_file_atomic(bad, doc.dump());
  EXPECT_EQ(run_empc("grid show " + bad.string()).code, 1);
  std::filesystem::remove(bad);
  EXPECT_EQ(run_empc("grid show").code, 2);  // the file argument is required
}

TEST(CmdGrid, PlotWritesTheHeatMaps) {
  const auto dir = std::filesystem::temp_directory_path() / "empc_test_cmd_grid_plots";
  std::filesystem::remove_all(dir);
  const CommandResult r = run_empc("grid plot " + grid_file().string() + " -o " + dir.string());
  ASSERT_EQ(r.code, 0);
  for (const char* f : {"setpoints.png", "feedforward.png", "fit.png", "engine.png"})
    EXPECT_GT(std::filesystem::file_size(dir / f), 1000u) << f;
  std::filesystem::remove_all(dir);
}
