#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "common/atomic_file.hpp"
#include "tools/engine/engine_parameters.hpp"

namespace fs = std::filesystem;

namespace {

struct Result {
  int code;
  std::string out, err;
};

// Runs the real empc binary; stdout and stderr captured separately.
Result run_empc(const std::string& args) {
  const fs::path err_file =
      fs::temp_directory_path() / ("empc-engine-cli-" + std::to_string(::getpid()) + ".err");
  const std::string cmd = std::string(EMPC_BINARY) + " " + args + " 2>" + err_file.string();
  FILE* p = popen(cmd.c_str(), "r");
  std::string out;
  std::array<char, 4096> buf{};
  while (p && fgets(buf.data(), buf.size(), p)) out += buf.data();
  const int status = p ? pclose(p) : -1;
  std::string err = fs::exists(err_file) ? empc::read_file(err_file) : "";
  fs::remove(err_file);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out, err};
}

fs::path scratch(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("empc-engine-cli-" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d / name;
}

}  // namespace

TEST(EngineCli, SteadyJsonHasEveryOutputAndBalances) {
  const Result r = run_empc("engine steady --ne 1500 --fuel 110 --egr 80 --vgt 75 --json");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  for (const char* k : {"p_im_Pa", "p_em_Pa", "x_egr", "W_c_kg_s", "W_egr_kg_s", "lambda_O",
                        "omega_t_rad_s", "M_e_Nm"})
    ASSERT_TRUE(j.contains(k)) << k;
  EXPECT_TRUE(j["converged"].get<bool>());
  EXPECT_LE(j["mass_balance_intake_rel"].get<double>(), 1e-9);
  EXPECT_GT(j["p_im_Pa"].get<double>(), 1e5);
}

TEST(EngineCli, OutOfRangeOrNonFiniteInputsAreUsageErrors) {
  for (const char* args :
       {"--ne 2500 --fuel 110 --egr 80 --vgt 75", "--ne 1500 --fuel 300 --egr 80 --vgt 75",
        "--ne 1500 --fuel 110 --egr -1 --vgt 75", "--ne 1500 --fuel 110 --egr 80 --vgt 10",
        "--ne nan --fuel 110 --egr 80 --vgt 75"}) {
    const Result r = run_empc(std::string("engine steady ") + args);
    EXPECT_EQ(r.code, 2) << args;
    EXPECT_NE(r.err.find("range"), std::string::npos) << args << ": " << r.err;
  }
}

TEST(EngineCli, BadParameterFileNamesTheParameter) {
  auto doc = nlohmann::json::parse(empc::read_file(empc::engine::default_engine_parameter_path()));
  doc["parameters"]["egr"].erase("tau_egr2");
  const fs::path file = scratch("no_tau.json");
  empc::write_file_atomic(file, doc.dump());
  const Result r =
      run_empc("engine steady --ne 1500 --fuel 110 --egr 80 --vgt 75 --engine " + file.string());
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("parameters.egr.tau_egr2"), std::string::npos) << r.err;
}

TEST(EngineCli, StepWritesTheDocumentedCsv) {
  const fs::path csv = scratch("step.csv");
  const Result r = run_empc(
      "engine step --ne 1500 --fuel 110 --egr 80 --vgt 75 --to-vgt 65 --at 0.5 "
      "--seconds 2 --no-plot --json -o " +
      csv.string());
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string text = empc::read_file(csv);
  EXPECT_EQ(text.substr(0, text.find('\n')),
            "t_s,n_e_rpm,u_delta_mg,u_egr_pct,u_vgt_pct,p_im_Pa,p_em_Pa,x_egr,W_c_kg_s,"
            "W_egr_kg_s,lambda_O,omega_t_rad_s,M_e_Nm");
  EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), 1 + 101);  // header + t = 0..2 s
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["rows"].get<int>(), 101);
  // Non-minimum phase: W_c dips below the start before rising.
  EXPECT_LT(j["W_c_min_kg_s"].get<double>(), j["start"]["W_c_kg_s"].get<double>());
}

TEST(EngineCli, BenchEngineReportsRealTimeFactorAndRhsCount) {
  const Result r = run_empc("bench engine --seconds 60 --json");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_NEAR(j["simulated_s"].get<double>(), 60, 1e-9);
  EXPECT_GT(j["rhs_evaluations"].get<long>(), 3000);
  EXPECT_GT(j["real_time_factor"].get<double>(), 0);
  EXPECT_TRUE(j["states_in_range"].get<bool>());
}

TEST(EngineCli, FullloadAndCycleWhtc) {
  Result r = run_empc("engine fullload --step 250 --json");
  ASSERT_EQ(r.code, 0) << r.err;
  auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["curve"].size(), 7u);  // 500, 750, ..., 2000
  EXPECT_GT(j["gtr4"]["n_pref_rpm"].get<double>(), j["gtr4"]["n_lo_rpm"].get<double>());
  const fs::path csv = scratch("whtc.csv");
  r = run_empc("engine cycle whtc --json -o " + csv.string());
  ASSERT_EQ(r.code, 0) << r.err;
  j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["rows"].get<int>(), 90000);
  const std::string text = empc::read_file(csv);
  EXPECT_EQ(text.substr(0, text.find('\n')), "t_s,n_e_rpm,torque_Nm,u_delta_mg");
  EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), 90001);
}
