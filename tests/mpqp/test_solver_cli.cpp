// `empc mpqp solve | check | plot | generate` on real files: exit codes, the --json keys, the PNG,
// the errors on a bad problem file, and the generated problem.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "mpqp/airpath_mpc.hpp"
#include "mpqp/benchmarks.hpp"
#include "mpqp/partition_io.hpp"
#include "mpqp/problem.hpp"

namespace fs = std::filesystem;

namespace {

struct CliRun {
  int code;
  std::string out, err;
};

CliRun run_empc(const std::string& args, const fs::path& dir) {
  const fs::path err = dir / "stderr.txt";
  const std::string cmd = std::string(EMPC_BINARY) + " " + args + " 2>" + err.string();
  FILE* p = popen(cmd.c_str(), "r");
  std::string out;
  std::array<char, 4096> buf{};
  while (p && fgets(buf.data(), buf.size(), p)) out += buf.data();
  const int status = p ? pclose(p) : -1;
  std::ifstream ef(err);
  std::string e((std::istreambuf_iterator<char>(ef)), std::istreambuf_iterator<char>());
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out, e};
}

class MpqpCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("empc_mpqp_cli_" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

}  // namespace

TEST_F(MpqpCli, SolveCheckPlotRoundTrip) {
  const empc::mpqp::Problem P = empc::mpqp::double_integrator_mpc(5);
  const fs::path prob = dir_ / "problem.json", part = dir_ / "partition.json",
                 png = dir_ / "slice.png";
  empc::mpqp::save_problem(P, prob);
  const CliRun solve =
      run_empc("mpqp solve " + prob.string() + " -o " + part.string() + " --json", dir_);
  ASSERT_EQ(solve.code, 0) << solve.err;
  const auto js = nlohmann::json::parse(solve.out);
  for (const char* key : {"regions", "seconds", "n", "m", "p"})
    EXPECT_TRUE(js.contains(key)) << key;
  EXPECT_EQ(js["n"], P.n());
  EXPECT_EQ(js["m"], P.m());
  EXPECT_EQ(js["p"], P.p());
  const auto loaded = empc::mpqp::load_partition(part);
  EXPECT_EQ(js["regions"], loaded.regions.size());
  EXPECT_GT(loaded.regions.size(), 10u);

  const CliRun check = run_empc(
      "mpqp check " + part.string() + " " + prob.string() + " --samples 3000 --json", dir_);
  ASSERT_EQ(check.code, 0) << check.err;
  const auto jc = nlohmann::json::parse(check.out);
  for (const char* key : {"samples", "uncovered", "max_error", "overlaps"})
    EXPECT_TRUE(jc.contains(key)) << key;
  EXPECT_EQ(jc["samples"], 3000);
  EXPECT_EQ(jc["uncovered"], 0);
  EXPECT_EQ(jc["overlaps"], 0);
  EXPECT_LE(jc["max_error"].get<double>(), 1e-8);

  const CliRun plot = run_empc("mpqp plot " + part.string() + " -o " + png.string(), dir_);
  ASSERT_EQ(plot.code, 0) << plot.err;
  ASSERT_TRUE(fs::exists(png));
  std::ifstream f(png, std::ios::binary);
  std::array<char, 8> magic{};
  f.read(magic.data(), 8);
  EXPECT_EQ(std::string(magic.data() + 1, 3), "PNG");
  EXPECT_GT(fs::file_size(png), 1000u);
}

TEST_F(MpqpCli, CheckFailsOnAPartitionOfAnotherProblem) {
  // The partition of one random system checked against another of the same shape and box.
  const fs::path p3 = dir_ / "p3.json", p6 = dir_ / "p6.json", part = dir_ / "part.json";
  empc::mpqp::save_problem(empc::mpqp::random_stable_mpc(2, 1, 4, 11), p3);
  empc::mpqp::save_problem(empc::mpqp::random_stable_mpc(2, 1, 4, 12), p6);
  ASSERT_EQ(run_empc("mpqp solve " + p3.string() + " -o " + part.string() + " --quiet", dir_).code,
            0);
  const CliRun check =
      run_empc("mpqp check " + part.string() + " " + p6.string() + " --samples 2000 --json", dir_);
  EXPECT_EQ(check.code, 1) << check.err;
  const auto jc = nlohmann::json::parse(check.out);
  EXPECT_GT(jc["max_error"].get<double>(), 1e-8);
}

TEST_F(MpqpCli, BadProblemFileIsNamedAndNothingIsWritten) {
  const fs::path prob = dir_ / "bad_problem.json", part = dir_ / "partition.json";
  auto j = empc::mpqp::problem_to_json(empc::mpqp::double_integrator_mpc(2));
  j["H"] = {{1.0, 0.0}, {0.0, -1.0}};  // not positive definite
  std::ofstream(prob) << j.dump();
  const CliRun solve = run_empc("mpqp solve " + prob.string() + " -o " + part.string(), dir_);
  EXPECT_EQ(solve.code, 1);
  EXPECT_NE(solve.err.find("bad_problem.json"), std::string::npos) << solve.err;
  EXPECT_NE(solve.err.find("'H'"), std::string::npos) << solve.err;
  EXPECT_FALSE(fs::exists(part));

  std::ofstream(prob) << "{\"H\": [[1]], ";  // truncated JSON
  const CliRun trunc = run_empc("mpqp solve " + prob.string() + " -o " + part.string(), dir_);
  EXPECT_EQ(trunc.code, 1);
  EXPECT_NE(trunc.err.find("bad_problem.json"), std::string::npos) << trunc.err;
  EXPECT_FALSE(fs::exists(part));

  EXPECT_EQ(run_empc("mpqp solve " + (dir_ / "missing.json").string() + " -o x.json", dir_).code,
            2);
}

TEST_F(MpqpCli, PlotRejectsBadSliceAndAxes) {
  const fs::path prob = dir_ / "problem.json", part = dir_ / "partition.json";
  empc::mpqp::save_problem(empc::mpqp::random_stable_mpc(3, 1, 3, 4), prob);
  ASSERT_EQ(
      run_empc("mpqp solve " + prob.string() + " -o " + part.string() + " --quiet", dir_).code, 0);
  const fs::path png = dir_ / "s.png";
  EXPECT_EQ(run_empc("mpqp plot " + part.string() + " --axes 0,0 -o " + png.string(), dir_).code,
            2);
  EXPECT_EQ(
      run_empc("mpqp plot " + part.string() + " --slice theta9=1 -o " + png.string(), dir_).code,
      2);
  const CliRun ok = run_empc("mpqp plot " + part.string() + " --axes 0,2 --slice theta1=0.5 -o " +
                                 png.string() + " --json",
                             dir_);
  ASSERT_EQ(ok.code, 0) << ok.err;
  EXPECT_GT(nlohmann::json::parse(ok.out)["polygons"].get<int>(), 1);
  EXPECT_TRUE(fs::exists(png));
}

// `empc mpqp generate` writes the generator's problem for the seed and options given.
TEST_F(MpqpCli, GenerateWritesTheSeedsProblem) {
  const fs::path prob = dir_ / "generated.json";
  const CliRun gen = run_empc(
      "mpqp generate --seed 7 --max-blocks 2 --max-horizon 15 -o " + prob.string() + " --json",
      dir_);
  ASSERT_EQ(gen.code, 0) << gen.err;
  empc::mpqp::RandomAirpathOptions o;
  o.max_blocks = 2;
  o.max_horizon = 15;
  const empc::mpqp::Problem expected =
      empc::mpqp::condense_airpath(empc::mpqp::random_airpath(7, o));
  const empc::mpqp::Problem P = empc::mpqp::load_problem(prob);
  EXPECT_EQ(P.name, expected.name);
  EXPECT_EQ(P.A, expected.A);
  EXPECT_EQ(P.H, expected.H);
  const auto js = nlohmann::json::parse(gen.out);
  EXPECT_EQ(js["n"], P.n());
  EXPECT_EQ(js["p"], 8);
}
