#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "common/atomic_file.hpp"
#include "common/error.hpp"
#include "engine_test_support.hpp"

namespace fs = std::filesystem;
using empc::InputError;
using namespace empc::engine;

namespace {

nlohmann::json shipped_json() {
  return nlohmann::json::parse(empc::read_file(default_engine_parameter_path()));
}

// Writes a modified copy of the parameter file and returns the error loading it raises.
std::string load_error(const nlohmann::json& doc, const std::string& raw_override = "") {
  const fs::path path = fs::temp_directory_path() /
                        ("empc-engine-param-test-" + std::to_string(::getpid()) + ".json");
  empc::write_file_atomic(path, raw_override.empty() ? doc.dump() : raw_override);
  std::string what;
  try {
    load_engine_parameters(path);
  } catch (const InputError& e) {
    what = e.what();
  }
  fs::remove(path);
  return what;
}

}  // namespace

TEST(EngineParameters, ShippedFileLoadsWithThePublishedValues) {
  const EngineParameters& p = test_support::shipped();
  EXPECT_DOUBLE_EQ(p.V_d, 0.01274);
  EXPECT_DOUBLE_EQ(p.n_cyl, 6);
  EXPECT_DOUBLE_EQ(p.tau_degr, 0.065);
  EXPECT_DOUBLE_EQ(p.tau_dvgt, 0.04);
  EXPECT_DOUBLE_EQ(p.K_egr, 1.8);
  EXPECT_DOUBLE_EQ(p.Q_c[1], p.Q_c[2]);  // symmetric
  EXPECT_EQ(p.ranges.n_e_min, 500);
  EXPECT_EQ(p.ranges.u_vgt_min, 20);
}

TEST(EngineParameters, MissingParameterIsNamed) {
  nlohmann::json doc = shipped_json();
  doc["parameters"]["turbine"].erase("K_t");
  const std::string e = load_error(doc);
  EXPECT_NE(e.find("parameters.turbine.K_t"), std::string::npos) << e;
  EXPECT_NE(e.find("missing"), std::string::npos) << e;
}

TEST(EngineParameters, NonFiniteOrWrongTypeParameterIsNamed) {
  nlohmann::json doc = shipped_json();
  doc["parameters"]["manifolds"]["V_im"] = "NaN";
  std::string e = load_error(doc);
  EXPECT_NE(e.find("parameters.manifolds.V_im"), std::string::npos) << e;
  EXPECT_NE(e.find("finite"), std::string::npos) << e;

  // A number too large for a double parses as infinity.
  std::string raw = shipped_json().dump();
  const std::string key = "\"J_t\":0.0002";
  const auto at = raw.find(key);
  ASSERT_NE(at, std::string::npos);
  raw.replace(at, key.size(), "\"J_t\":1e999");
  e = load_error({}, raw);
  EXPECT_NE(e.find("J_t"), std::string::npos) << e;
}

TEST(EngineParameters, NonPositiveVolumeAndBadVectorsAreNamed) {
  nlohmann::json doc = shipped_json();
  doc["parameters"]["manifolds"]["V_em"] = -0.02;
  std::string e = load_error(doc);
  EXPECT_NE(e.find("parameters.manifolds.V_em"), std::string::npos) << e;
  doc = shipped_json();
  doc["parameters"]["compressor"]["c_wpsiVec"] = {1.0, 2.0};
  e = load_error(doc);
  EXPECT_NE(e.find("parameters.compressor.c_wpsiVec"), std::string::npos) << e;
  doc = shipped_json();
  doc["input_ranges"]["n_e_rpm"] = {2000, 500};
  e = load_error(doc);
  EXPECT_NE(e.find("input_ranges.n_e_rpm"), std::string::npos) << e;
}
