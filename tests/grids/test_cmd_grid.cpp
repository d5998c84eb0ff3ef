// `empc grid show` and `empc grid plot` on a grid built from the linear test plant, through the
// real binary.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "common/atomic_file.hpp"
#include "grids/grid_build.hpp"
#include "test_plants.hpp"

namespace g = empc::grids;

namespace {

struct CommandResult {
  int code;
  std::string out;
};

CommandResult run_empc(const std::string& args) {
  const std::string cmd = std::string(EMPC_BINARY) + " " + args + " 2>/dev/null";
  FILE* p = popen(cmd.c_str(), "r");
  std::string out;
  std::array<char, 4096> buf{};
  while (p && fgets(buf.data(), buf.size(), p)) out += buf.data();
  const int status = p ? pclose(p) : -1;
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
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
