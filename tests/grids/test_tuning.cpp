// Tuning regions: the default config, region lookup, boundary variants, and rejected configs.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "common/error.hpp"
#include "common/json_read.hpp"
#include "grids/grid_config.hpp"
#include "grids/tuning_regions.hpp"
#include "grids/weights_file.hpp"
#include "tests/support/config_rejects.hpp"

namespace g = empc::grids;

namespace {

const std::filesystem::path kDefault =
    std::filesystem::path(EMPC_SOURCE_DIR) / "data/config/grid.json";

nlohmann::json default_tuning_json() {
  return empc::JsonReader::from_file(kDefault).doc().at("tuning");
}

}  // namespace

TEST(GridConfig, DefaultConfigLoadsAndCoversTheEngine) {
  const g::GridConfig c = g::load_grid_config(kDefault);
  ASSERT_EQ(c.n_e_rpm.size(), 9u);
  ASSERT_EQ(c.fuel_mg.size(), 11u);
  EXPECT_EQ(c.n_e_rpm.front(), 500);
  EXPECT_EQ(c.n_e_rpm.back(), 2000);
  EXPECT_EQ(c.dt_s, 0.02);
  EXPECT_EQ(c.tuning.regions.size(), 7u);
  EXPECT_GT(c.calibration.lambda_target, c.limits.lambda_min);
  // The fuel axis reaches the highest full-load fuel, so the grid covers the whole engine map.
  double top = 0;
  for (double q : c.full_load_fuel_mg) top = std::max(top, q);
  EXPECT_GE(c.fuel_mg.back(), top);
  EXPECT_DOUBLE_EQ(g::full_load_fuel(c, 300), c.full_load_fuel_mg.front());  // clamped
}

TEST(Tuning, EveryOperatingPointFallsInExactlyOneRegion) {
  const auto c = g::read_tuning_config(empc::JsonReader(default_tuning_json(), "grid.json"));
  for (double n : {500.0, 1100.0, 1149.9, 1150.0, 2000.0, 2500.0})
    for (double q : {10.0, 119.0, 120.0, 250.0})
      for (double x : {0.0, 0.149, 0.15, 0.35, 0.95}) {
        const int k = g::region_of(c, n, q, x);
        ASSERT_GE(k, 0);
        const auto& r = c.regions[static_cast<std::size_t>(k)];
        EXPECT_TRUE(n >= r.n_e_lo && n < r.n_e_hi && q >= r.fuel_lo && q < r.fuel_hi &&
                    x >= r.x_egr_lo && x < r.x_egr_hi);
      }
  // Outside the span: clamped onto it rather than lost.
  EXPECT_GE(g::region_of(c, 5000, 1000, 2.0), 0);
}

TEST(Tuning, PointsNearAnEgrBoundaryNeedBothVariants) {
  const auto c = g::read_tuning_config(empc::JsonReader(default_tuning_json(), "grid.json"));
  // Low fuel, high speed: split at x_egr = 0.15 with a band of 0.02.
  const auto near = g::tuning_variants(c, 1500, 50, 0.16);
  ASSERT_EQ(near.size(), 2u);
  EXPECT_EQ(near[0].region, g::region_of(c, 1500, 50, 0.16));
  EXPECT_EQ(near[1].region, g::region_of(c, 1500, 50, 0.10));
  EXPECT_DOUBLE_EQ(near[1].x_egr_hi, 0.15);
  EXPECT_EQ(g::tuning_variants(c, 1500, 50, 0.30).size(), 1u);
  // The low-speed high-fuel region has no x_egr split: one variant whatever x_egr is.
  EXPECT_EQ(g::tuning_variants(c, 600, 200, 0.15).size(), 1u);
}

TEST(Tuning, RejectsGapsOverlapsWrongCountsAndIndefiniteWeights) {
  auto j = default_tuning_json();
  auto gap = j;
  gap["regions"][0]["x_egr"] = {0.0, 0.10};  // leaves [0.10, 0.15) uncovered
  EXPECT_THROW(g::read_tuning_config(empc::JsonReader(gap, "t")), empc::InputError);
  auto six = j;
  six["regions"].erase(6);
  EXPECT_THROW(g::read_tuning_config(empc::JsonReader(six, "t")), empc::InputError);
  auto bad_r = j;
  bad_r["regions"][2]["R"] = {{1.0, 0.0}, {0.0, -1.0}};
  try {
    g::read_tuning_config(empc::JsonReader(bad_r, "t"));
    FAIL() << "indefinite R accepted";
  } catch (const empc::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("regions[2].R"), std::string::npos) << e.what();
  }
}

// The EGR driving-pressure bound: a key like the others (missing or out of range is an error
// naming it), and it must stay below the pumping-loss bound, else no point could use EGR.
TEST(GridConfig, EgrDrivingPressureBoundIsValidated) {
  const nlohmann::json base = empc::JsonReader::from_file(kDefault).doc();
  const auto path = std::filesystem::temp_directory_path() / "empc_test_dp_egr_min.json";
  const auto rejected = [&](const nlohmann::json& doc) {
    return empc::test::config_error(doc, path);
  };
  nlohmann::json doc = base;
  doc["calibration"]["dp_egr_min_bar"] = 0.1;
  EXPECT_EQ(rejected(doc), "");
  EXPECT_DOUBLE_EQ(g::load_grid_config(path).calibration.dp_egr_min_bar, 0.1);
  doc["calibration"]["dp_egr_min_bar"] = doc["calibration"]["dp_pump_max_bar"];
  std::string msg = rejected(doc);
  EXPECT_NE(msg.find("dp_egr_min_bar"), std::string::npos) << msg;
  EXPECT_NE(msg.find(path.string()), std::string::npos) << msg;
  doc["calibration"]["dp_egr_min_bar"] = -0.1;
  msg = rejected(doc);
  EXPECT_NE(msg.find("dp_egr_min_bar"), std::string::npos) << msg;
  doc["calibration"].erase("dp_egr_min_bar");
  msg = rejected(doc);
  EXPECT_NE(msg.find("dp_egr_min_bar"), std::string::npos) << msg;
  std::filesystem::remove(path);
}

TEST(WeightsFile, RoundTripsAndRejectsAnotherGridsRegionsOrABadWeight) {
  g::GridConfig c = g::load_grid_config(kDefault);
  std::vector<g::TuningRegion> regions = c.tuning.regions;
  regions[3].weights.R << 7, 1, 1, 9;
  regions[5].weights.Q_ff(1, 1) = 123;
  const auto dir = std::filesystem::temp_directory_path() / "empc_test_weights";
  std::filesystem::create_directories(dir);
  g::save_weights(regions, {{"by", "test"}}, dir / "w.json");
  const std::vector<g::TuningWeights> w = g::load_weights(dir / "w.json", c.tuning.regions);
  ASSERT_EQ(w.size(), regions.size());
  EXPECT_EQ(w[3].R, regions[3].weights.R);
  EXPECT_EQ(w[5].Q_ff, regions[5].weights.Q_ff);
  EXPECT_EQ(w[0].Q_e, regions[0].weights.Q_e);

  auto expect_error = [&](nlohmann::json doc, const std::string& key) {
    const auto p = dir / "bad.json";
    std::ofstream(p) << doc.dump();
    try {
      g::load_weights(p, c.tuning.regions);
      ADD_FAILURE() << "accepted a file with a bad " << key;
    } catch (const empc::InputError& e) {
      EXPECT_NE(std::string(e.what()).find("bad.json"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    }
  };
  const nlohmann::json good = empc::JsonReader::from_file(dir / "w.json").doc();
  nlohmann::json d = good;
  d["format"] = "empc-grid";
  expect_error(d, "format");
  d = good;
  d["regions"][2]["name"] = "elsewhere";
  expect_error(d, "name");
  d = good;
  d["regions"].erase(6);
  expect_error(d, "regions");
  d = good;
  d["regions"][1]["R"] = {{1, 0}, {0, -1}};  // not definite
  expect_error(d, "R");
}

TEST(GridConfig, BoostMarginAndEgrMinimumAreValidated) {
  const nlohmann::json base = empc::JsonReader::from_file(kDefault).doc();
  const auto path = std::filesystem::temp_directory_path() /
                    ("empc_test_boost_margin_" + std::to_string(::getpid()) + ".json");
  const auto rejected = [&](const nlohmann::json& doc) {
    return empc::test::config_error(doc, path);
  };
  const g::GridConfig c = g::load_grid_config(kDefault);
  // the boost bound is the MPC's own limit, copied from limits
  EXPECT_DOUBLE_EQ(c.calibration.p_im_max_bar, c.limits.p_im_max_bar);
  nlohmann::json doc = base;
  doc["calibration"]["x_egr_min"] = doc["calibration"]["x_egr_max"];
  std::string msg = rejected(doc);
  EXPECT_NE(msg.find("x_egr_min"), std::string::npos) << msg;
  EXPECT_NE(msg.find(path.string()), std::string::npos) << msg;
  doc = base;
  doc["calibration"]["p_im_margin_bar"] = -0.1;
  msg = rejected(doc);
  EXPECT_NE(msg.find("p_im_margin_bar"), std::string::npos) << msg;
  doc = base;
  doc["calibration"].erase("x_egr_min");
  msg = rejected(doc);
  EXPECT_NE(msg.find("x_egr_min"), std::string::npos) << msg;
  std::filesystem::remove(path);
}
