// `empc simulate` and `empc study` through the binary, and the study library's figures.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "common/atomic_file.hpp"
#include "common/error.hpp"
#include "explicit/blob_writer.hpp"
#include "grids/grid_config.hpp"
#include "sim_test_support.hpp"
#include "tools/engine/engine_parameters.hpp"
#include "tools/sim/engine_overrides.hpp"
#include "tools/sim/metrics.hpp"
#include "tools/sim/study.hpp"
#include "tools/sim/tuning.hpp"

namespace fs = std::filesystem;
namespace s = empc::sim;
using s::test::run_empc;

namespace {

fs::path temp_dir(const std::string& name) {
  const fs::path d =
      fs::temp_directory_path() / ("empc_test_sim_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::string quoted(const fs::path& p) {
  return "'" + p.string() + "'";
}

}  // namespace

TEST(SimCli, SimulateWritesTheCsvWithTheDocumentedColumns) {
  const fs::path dir = temp_dir("simulate");
  const auto r =
      run_empc("simulate --scenario steps --scheme lut-ff --impl online --grid " +
               quoted(s::test::real_grid_file()) + " -o " + quoted(dir) + " --json --quiet");
  ASSERT_EQ(r.code, 0) << r.out;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j.at("scheme"), "lut-ff");
  EXPECT_GT(j.at("e_p_im_bar").get<double>(), 0);
  std::istringstream csv(empc::read_file(j.at("csv").get<std::string>()));
  std::string header, line;
  std::getline(csv, header);
  EXPECT_EQ(header,
            "t_s,n_e_rpm,u_delta_mg,r_p_im_Pa,r_x_egr,p_im_Pa,x_egr,u_egr_pct,u_vgt_pct,"
            "u_ff_egr_pct,u_ff_vgt_pct,lambda_O,p_em_Pa,status");
  int rows = 0;
  while (std::getline(csv, line)) {
    ++rows;
    EXPECT_EQ(std::count(line.begin(), line.end(), ','), 13) << line;
  }
  EXPECT_EQ(rows, 45 * 50);  // the steps scenario: 45 s at 20 ms
  EXPECT_TRUE(fs::exists(j.at("png").get<std::string>()));
}

TEST(SimCli, BadScenarioIsAUsageError) {
  const auto r = run_empc(
      "simulate --scenario nowhere --grid " + quoted(s::test::real_grid_file()) + " -o /tmp/x",
      true);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.out.find("nowhere"), std::string::npos) << r.out;
}

TEST(SimCli, BadBlobFileIsNamed) {
  const fs::path dir = temp_dir("badblob");
  const fs::path blob = dir / "not_a.blob";
  empc::write_file_atomic(blob,
                          "this is not a controller blob, just some bytes long enough to "
                          "fill a header of 128 bytes ........................................"
                          "............................");
  const auto r = run_empc("simulate --impl explicit --blob " + quoted(blob) + " --grid " +
                              quoted(s::test::real_grid_file()) + " -o " + quoted(dir),
                          true);
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.out.find("not_a.blob"), std::string::npos) << r.out;
  const auto missing = run_empc("study --scenario steps --impl explicit --grid " +
                                    quoted(s::test::real_grid_file()) + " -o " + quoted(dir),
                                true);
  EXPECT_EQ(missing.code, 2) << missing.out;
  EXPECT_NE(missing.out.find("--blob"), std::string::npos) << missing.out;
}

TEST(SimStudy, MismatchStudyReportsThreeSchemesAgainstFbOnly) {
  s::StudyOptions o;
  o.grid = s::test::real_grid_file();
  o.out_dir = temp_dir("study");
  o.scenario = "mismatch";
  o.impl = s::Impl::Online;
  o.plots = false;
  o.quiet = true;
  const s::StudyResult r = s::run_study(o);
  ASSERT_EQ(r.schemes.size(), 3u);
  EXPECT_EQ(r.schemes[0].scheme, "fb");
  EXPECT_EQ(r.schemes[0].d_e_p_im_pct, 0.0);
  for (const s::SchemeRow& row : r.schemes) {
    EXPECT_GT(row.m.e_p_im_bar, 0);
    EXPECT_NEAR(row.d_e_x_egr_pct,
                100 * (row.m.e_x_egr - r.schemes[0].m.e_x_egr) / r.schemes[0].m.e_x_egr, 1e-9);
  }
  const nlohmann::json j =
      nlohmann::json::parse(empc::read_file(o.out_dir / "study_mismatch.json"));
  ASSERT_EQ(j.at("schemes").size(), 3u);
  EXPECT_EQ(j["schemes"][2]["scheme"], "mpc-ff");
  EXPECT_DOUBLE_EQ(j["schemes"][1]["e_x_egr"].get<double>(), r.schemes[1].m.e_x_egr);
  EXPECT_TRUE(fs::exists(o.out_dir / "study_mismatch.md"));
  EXPECT_TRUE(fs::exists(o.out_dir / "mismatch_mpc-ff_online.csv"));
}

TEST(SimMetrics, FiguresOfAHandMadeTrace) {
  s::Trace t;
  // three samples: errors 0.1/0.2/0.3 bar and 0.01/0/0.02; lambda below 1.2 once while fuelled,
  // once in a fuel cut (not counted); p_im above 3.2 bar once
  auto row = [](double p, double r, double x, double rx, double lam, double fuel, double egr,
                double vgt) {
    return s::TraceRow{0, 1000, fuel, r * 1e5, rx, p * 1e5, x, egr, vgt, 0, 0, lam, 2e5, 0, 50};
  };
  t.rows = {row(1.1, 1.0, 0.21, 0.2, 1.1, 50, 10, 60), row(3.4, 3.2, 0.2, 0.2, 1.0, 0, 14, 55),
            row(1.3, 1.0, 0.18, 0.2, 2.0, 50, 12, 100)};
  const s::RunMetrics m = s::run_metrics(t, s::EngineLimits{}, 0.02, 100);
  EXPECT_NEAR(m.e_p_im_bar, 0.2, 1e-12);
  EXPECT_NEAR(m.e_x_egr, 0.01, 1e-12);
  EXPECT_NEAR(m.e_p_im_bar_fuelled, 0.2, 1e-12);  // rows 1 and 3: (0.1 + 0.3) / 2
  EXPECT_NEAR(m.e_x_egr_fuelled, 0.015, 1e-12);   // (0.01 + 0.02) / 2
  EXPECT_NEAR(m.smoke_s, 0.02, 1e-12);
  EXPECT_NEAR(m.p_im_over_s, 0.02, 1e-12);
  EXPECT_NEAR(m.lambda_min_seen, 1.1, 1e-12);
  EXPECT_NEAR(m.vgt_excursion_pct, 50, 1e-12);
  EXPECT_NEAR(m.vgt_open_s, 0.02, 1e-12);
  EXPECT_NEAR(m.travel_egr_pct, 4 + 2, 1e-12);
  EXPECT_NEAR(m.travel_vgt_pct, 5 + 45, 1e-12);
}

TEST(SimEngine, ParameterScalesApplyAndUnknownNamesAreRejected) {
  const auto p =
      empc::engine::load_engine_parameters(empc::engine::default_engine_parameter_path());
  const auto q = s::scale_parameters(p, {{"A_vgtmax", 1.1}, {"eta_tmmax", 0.9}});
  EXPECT_DOUBLE_EQ(q.A_vgtmax, 1.1 * p.A_vgtmax);
  EXPECT_DOUBLE_EQ(q.eta_tmmax, 0.9 * p.eta_tmmax);
  EXPECT_DOUBLE_EQ(q.A_egrmax, p.A_egrmax);
  EXPECT_THROW(s::scale_parameters(p, {{"A_vgt", 1.1}}), empc::InputError);
  EXPECT_THROW(s::scale_parameters(p, {{"A_egrmax", -1}}), empc::InputError);
}

TEST(SimTuning, SearchNeverEndsWorseAndLeavesUnvisitedRegionsAlone) {
  const empc::grids::Grid& grid = s::test::real_grid();
  s::TuningOptions o;
  o.scenario = "mismatch";  // 1500 rpm, 60 and 110 mg: the high-speed, low-fuel regions
  o.max_evals = 6;
  o.quiet = true;
  const s::TuningResult r = s::tune_regions(
      grid, empc::engine::load_engine_parameters(empc::engine::default_engine_parameter_path()), o);
  ASSERT_EQ(r.regions.size(), grid.regions.size());
  EXPECT_NEAR(r.cost_default, 2 + o.travel_weight, 1e-12);  // J of the defaults, by definition
  EXPECT_LE(r.cost_tuned, r.cost_default + 1e-9);
  int visited = 0;
  for (const s::RegionTuning& t : r.regions) {
    if (!t.visited) {
      EXPECT_EQ(t.evals, 0);
      EXPECT_EQ(r.tuned.regions[static_cast<std::size_t>(t.region)].weights.Q_e,
                grid.regions[static_cast<std::size_t>(t.region)].weights.Q_e);
    } else {
      ++visited;
      EXPECT_LE(t.cost_after, t.cost_before + 1e-12);
    }
  }
  EXPECT_GE(visited, 1);
  EXPECT_LT(visited, 7);
  // the tuned config round-trips through the config reader
  const fs::path dir = temp_dir("tuning");
  s::write_tuned_config(fs::path(EMPC_SOURCE_DIR) / "data/config/grid.json", r, dir / "c.json");
  const auto c = empc::grids::load_grid_config(dir / "c.json");
  for (std::size_t i = 0; i < c.tuning.regions.size(); ++i)
    EXPECT_TRUE(c.tuning.regions[i].weights.Q_e.isApprox(r.tuned.regions[i].weights.Q_e, 1e-12));
}

TEST(SimStudy, CompareRunsBothImplementationsAndReportsTheirDifference) {
  // A blob of the unconstrained laws (sim_test_support.hpp) on a grid whose state and input
  // limits are far away: explicit and online then compute the same moves, and the study's
  // comparison must say so on the same inputs. (The closed loops may part, on the scenario and
  // at the node: without limits the one-block law winds up against the engine's clamped
  // actuators, and that loop grows any rounding difference. The compiled blob's test below
  // holds the loops to 1e-6 at a node.)
  empc::grids::Grid grid = s::test::real_grid();
  for (empc::grids::GridPoint& p : grid.points) {
    // so far that even the wind-up of an unreachable set-point (the engine clamps its inputs)
    // never reaches them
    p.u_min = Eigen::Vector2d::Constant(-1e9);
    p.u_max = Eigen::Vector2d::Constant(1e9);
    p.d = Eigen::VectorXd::Constant(p.d.size(), 1e9);
  }
  const fs::path dir = temp_dir("compare");
  empc::grids::save_grid(grid, dir / "grid.json");
  const std::vector<std::uint8_t> blob = empc::expl::write_blob(
      s::test::unconstrained_table(s::build_online_grid(grid)), empc::expl::BlobScalar::Float64);
  empc::write_file_atomic(dir / "c.blob",
                          std::string(reinterpret_cast<const char*>(blob.data()), blob.size()));
  s::StudyOptions o;
  o.grid = dir / "grid.json";
  o.blob = dir / "c.blob";
  o.out_dir = dir;
  o.scenario = "mismatch";
  o.impl = s::Impl::Explicit;
  o.compare = true;
  o.plots = false;
  o.quiet = true;
  const s::StudyResult r = s::run_study(o);
  ASSERT_EQ(r.compare.size(), 3u);
  for (const s::CompareRow& c : r.compare) {
    EXPECT_LT(c.same_inputs_du_pct, 1e-6) << c.scheme;
    EXPECT_TRUE(std::isfinite(c.d.max_any()) && std::isfinite(c.node.max_any())) << c.scheme;
  }
  EXPECT_TRUE(fs::exists(dir / "mismatch_fb_explicit.csv"));
  EXPECT_TRUE(fs::exists(dir / "mismatch_fb_online.csv"));
  const nlohmann::json j = nlohmann::json::parse(empc::read_file(dir / "study_mismatch.json"));
  EXPECT_EQ(j.at("explicit_vs_online").size(), 3u);
}

TEST(SimStudy, CompiledBlobEqualsTheOnlineMpcOnTheSameInputsAndAtANode) {
  // The real grid compiled by `empc compile` (horizon 10 to keep the test short; the shipped
  // design's blocks and constrained steps), then `empc study --compare` through the binary: the
  // online controllers must take the blob's design from its manifest, the laws must agree on the
  // same inputs, and the two closed loops held at a grid node must agree within 1e-6 (#8).
  const fs::path dir = temp_dir("compiled");
  const s::test::CommandResult c =
      run_empc("compile " + quoted(s::test::real_grid_file()) + " -o " + quoted(dir / "c.blob") +
               " --horizon 10 --no-cache --quiet");
  ASSERT_EQ(c.code, 0);
  const s::test::CommandResult r =
      run_empc("study --scenario steps --grid " + quoted(s::test::real_grid_file()) + " --blob " +
               quoted(dir / "c.blob") + " --compare --no-plot --quiet --json -o " + quoted(dir));
  ASSERT_EQ(r.code, 0) << r.out;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j.at("explicit_vs_online").size(), 3u);
  for (const nlohmann::json& row : j.at("explicit_vs_online")) {
    SCOPED_TRACE(row.at("scheme").get<std::string>());
    EXPECT_LT(row.at("same_inputs_du_pct").get<double>(), 1e-6);
    EXPECT_LT(row.at("node").at("max").get<double>(), 1e-6);
  }
  // the node is a feasible grid node
  const empc::grids::Grid& grid = s::test::real_grid();
  bool on_node = false;
  for (const empc::grids::GridPoint& p : grid.points)
    on_node |= p.feasible && p.n_e_rpm == j.at("compare_node").at("n_e_rpm").get<double>() &&
               p.fuel_mg == j.at("compare_node").at("fuel_mg").get<double>();
  EXPECT_TRUE(on_node);
  // and a blob without its manifest is refused for the comparison, naming the manifest
  fs::copy_file(dir / "c.blob", dir / "bare.blob");
  const s::test::CommandResult bare =
      run_empc("study --scenario steps --grid " + quoted(s::test::real_grid_file()) + " --blob " +
                   quoted(dir / "bare.blob") + " --compare --no-plot --quiet -o " + quoted(dir),
               true);
  EXPECT_NE(bare.code, 0);
  EXPECT_NE(bare.out.find("bare.blob.json"), std::string::npos) << bare.out;
  fs::remove_all(dir);
}
