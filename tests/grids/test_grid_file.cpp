// The grid loader's strictness: what a broken file must produce.
#include <gtest/gtest.h>

#include "common/error.hpp"
#include "grids/grid_build.hpp"
#include "test_plants.hpp"

namespace g = empc::grids;
using empc::grids::test::LinearTestPlant;

namespace {

nlohmann::json valid_grid_json() {
  static const nlohmann::json doc = [] {
    g::GridConfig c =
        g::load_grid_config(std::filesystem::path(EMPC_SOURCE_DIR) / "data/config/grid.json");
    c.excitation.train_s = 4;
    c.excitation.valid_s = 2;
    c.excitation.hold_max_s = 1.0;  // short records: short holds, so every channel moves
    LinearTestPlant plant;
    g::BuildOptions o;
    o.quiet = true;
    return g::grid_to_json(g::build_grid(c, plant, plant, o));
  }();
  return doc;
}

std::string load_error(const nlohmann::json& doc) {
  try {
    g::grid_from_json(doc, "grid.json");
  } catch (const empc::InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(GridFile, AValidFileLoads) {
  const g::Grid grid = g::grid_from_json(valid_grid_json(), "grid.json");
  EXPECT_EQ(grid.points.size(), 99u);
  EXPECT_TRUE(grid.warnings.empty());
}

TEST(GridFile, RejectsAGridThatIsNotNineByEleven) {
  auto doc = valid_grid_json();
  doc["fuel_mg"].erase(10);
  EXPECT_NE(load_error(doc).find("'fuel_mg'"), std::string::npos) << load_error(doc);
  doc = valid_grid_json();
  doc["points"].erase(98);
  EXPECT_NE(load_error(doc).find("99 points"), std::string::npos) << load_error(doc);
}

TEST(GridFile, RejectsMissingFieldsNamingThePoint) {
  auto doc = valid_grid_json();
  doc["points"][37].erase("B_f");
  const std::string e = load_error(doc);
  EXPECT_NE(e.find("points[37].B_f"), std::string::npos) << e;
  EXPECT_NE(e.find("missing"), std::string::npos) << e;
}

TEST(GridFile, RejectsNonFiniteEntries) {
  auto doc = valid_grid_json();
  doc["points"][5]["A"][1][0] = nullptr;  // what a NaN becomes in JSON
  const std::string e = load_error(doc);
  EXPECT_NE(e.find("points[5].A"), std::string::npos) << e;
  EXPECT_NE(e.find("entry (1, 0)"), std::string::npos) << e;
}

TEST(GridFile, RejectsWrongVersionAndOutOfOrderPoints) {
  auto doc = valid_grid_json();
  doc["version"] = 1;  // the version before the calibration margins
  EXPECT_NE(load_error(doc).find("'version'"), std::string::npos);
  doc = valid_grid_json();
  std::swap(doc["points"][3], doc["points"][4]);
  EXPECT_NE(load_error(doc).find("points[3].i"), std::string::npos) << load_error(doc);
}

TEST(GridFile, FlagsAnUnstableModelNamingThePoint) {
  auto doc = valid_grid_json();
  doc["points"][12]["A"] = {{1.02, 0.0}, {0.0, 0.5}};
  const g::Grid grid = g::grid_from_json(doc, "grid.json");
  ASSERT_EQ(grid.warnings.size(), 1u);
  EXPECT_NE(grid.warnings[0].find("point (1, 1)"), std::string::npos) << grid.warnings[0];
  EXPECT_NE(grid.warnings[0].find("not stable"), std::string::npos);
}

TEST(GridFile, RejectsAnInfeasiblePointWithoutASource) {
  auto doc = valid_grid_json();
  doc["points"][0]["feasible"] = false;
  doc["points"][0]["carried_from"] = nullptr;
  EXPECT_NE(load_error(doc).find("points[0].carried_from"), std::string::npos) << load_error(doc);
}
