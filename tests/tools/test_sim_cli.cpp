// `empc simulate` and `empc study` through the binary, and the study library's figures.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "common/atomic_file.hpp"
#include "common/error.hpp"
#include "explicit/blob/blob_writer.hpp"
#include "grids/grid_config.hpp"
#include "sim_test_support.hpp"
#include "tools/engine/engine_parameters.hpp"
#include "tools/sim/engine_overrides.hpp"
#include "tools/sim/metrics.hpp"
#include "tools/sim/random_drive.hpp"
#include "tools/sim/study.hpp"
#include "tools/sim/training.hpp"
#include "tools/sim/tuning.hpp"
#include "tools/sim/verdict.hpp"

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
            "u_ff_egr_pct,u_ff_vgt_pct,lambda_O,p_em_Pa,status,r_x_egr_applied");
  int rows = 0;
  while (std::getline(csv, line)) {
    ++rows;
    EXPECT_EQ(std::count(line.begin(), line.end(), ','), 14) << line;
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
  o.training = {"mismatch"};  // 1500 rpm, 60 and 110 mg: the high-speed, low-fuel regions
  o.phases = {s::TuningPhase::Fb};
  o.shared_evals = 4;
  o.region_evals = 2;
  o.engine_variants = 1;
  o.quiet = true;
  const s::TuningResult r = s::tune_weights(
      grid, empc::engine::load_engine_parameters(empc::engine::default_engine_parameter_path()), o);
  // the scenario on the nominal engine, then on the drawn variant, which runs differently
  ASSERT_EQ(r.before.size(), 2u);
  ASSERT_EQ(r.after.size(), 2u);
  EXPECT_EQ(r.before[1].scenario, "mismatch @ variant 1");
  EXPECT_FALSE(r.before[0].cost.failed);
  EXPECT_FALSE(r.before[1].cost.failed);
  EXPECT_NE(r.before[0].m.e_p_im_bar, r.before[1].m.e_p_im_bar);
  ASSERT_EQ(r.variants.size(), 1u);
  // the cost is the documented sum of scaled terms, and the search keeps only improvements
  const s::CostTerms c = s::cost_terms(r.before[0].m);
  EXPECT_NEAR(c.p, r.before[0].m.e_p_im_bar / s::kCostScaleP_bar, 1e-12);
  // the search keeps only moves that lower the mean over both engines
  EXPECT_LE(r.after[0].cost.total() + r.after[1].cost.total(),
            r.before[0].cost.total() + r.before[1].cost.total() + 1e-9);
  ASSERT_FALSE(r.steps.empty());
  EXPECT_EQ(r.steps[0].region, -1);  // the shared stage first
  for (const s::TuningStep& t : r.steps) {
    EXPECT_LE(t.cost_after, t.cost_before + 1e-12);
    EXPECT_LE(t.evals, t.region < 0 ? o.shared_evals : o.region_evals);
  }
  int visited = 0;
  for (std::size_t i = 0; i < grid.regions.size(); ++i) {
    if (r.visited[i]) {
      ++visited;
      continue;
    }
    // only the shared move touches a region the training set never visits
    const auto expected =
        r.steps[0].kept ? s::moved(grid.regions[i].weights, s::TuningPhase::Fb, r.steps[0].move)
                        : grid.regions[i].weights;
    EXPECT_TRUE(r.weights_after[i].R.isApprox(expected.R, 1e-12));
    EXPECT_TRUE(r.weights_after[i].Q_e.isApprox(expected.Q_e, 1e-12));
  }
  EXPECT_GE(visited, 1);
  EXPECT_LT(visited, 7);
  // the tuned config round-trips through the config reader, FB and FF weights alike
  const fs::path dir = temp_dir("tuning");
  s::write_tuned_config(fs::path(EMPC_SOURCE_DIR) / "data/config/grid.json", r, dir / "c.json");
  const auto cfg = empc::grids::load_grid_config(dir / "c.json");
  for (std::size_t i = 0; i < cfg.tuning.regions.size(); ++i) {
    EXPECT_TRUE(cfg.tuning.regions[i].weights.Q_e.isApprox(r.tuned.regions[i].weights.Q_e, 1e-12));
    EXPECT_TRUE(cfg.tuning.regions[i].weights.R.isApprox(r.tuned.regions[i].weights.R, 1e-12));
    EXPECT_TRUE(
        cfg.tuning.regions[i].weights.R_ff.isApprox(r.tuned.regions[i].weights.R_ff, 1e-12));
  }
}

TEST(SimTuning, EngineVariantsAreSeededDrawsWithinTheSpread) {
  const auto a = s::draw_engine_variants(3, 0.1, 7), b = s::draw_engine_variants(3, 0.1, 7);
  const auto c = s::draw_engine_variants(3, 0.1, 8);
  ASSERT_EQ(a.size(), 3u);
  EXPECT_TRUE(s::draw_engine_variants(0, 0.1, 7).empty());
  bool differs = false;
  for (std::size_t k = 0; k < a.size(); ++k) {
    ASSERT_EQ(a[k].size(), 3u);
    for (std::size_t j = 0; j < 3; ++j) {
      EXPECT_EQ(a[k][j].name, b[k][j].name);
      EXPECT_EQ(a[k][j].factor, b[k][j].factor);  // the same seed, the same engines
      EXPECT_GE(a[k][j].factor, 0.9);
      EXPECT_LE(a[k][j].factor, 1.1);
      differs = differs || a[k][j].factor != c[k][j].factor;
    }
    EXPECT_EQ(a[k][0].name, "A_vgtmax");
    EXPECT_EQ(a[k][2].name, "eta_tmmax");
  }
  EXPECT_TRUE(differs) << "another seed draws other engines";
  // every name is one scale_parameters takes
  const auto p =
      empc::engine::load_engine_parameters(empc::engine::default_engine_parameter_path());
  EXPECT_NO_THROW(s::scale_parameters(p, a[0]));
}

TEST(SimTuning, MovesScaleRatiosAndKeepWeightsDefinite) {
  empc::grids::TuningWeights w;
  w.Q_e << 100, 10, 10, 2500;
  w.R << 4, 1, 1, 4;
  const auto m = s::moved(w, s::TuningPhase::Fb, {1, -1, 2});
  EXPECT_DOUBLE_EQ(m.Q_e(0, 0), 100);     // p_im's weight is the reference
  EXPECT_NEAR(m.Q_e(1, 1), 25000, 1e-9);  // x_egr x10
  EXPECT_NEAR(m.Q_e(0, 1), 10 * std::sqrt(10.0), 1e-9);
  EXPECT_NEAR(m.R(0, 0), 0.4, 1e-12);
  EXPECT_NEAR(m.R(1, 1), 400, 1e-9);
  EXPECT_TRUE(m.R.isApprox(m.R.transpose()));
  EXPECT_GT(m.R.llt().matrixL().determinant(), 0);
  EXPECT_EQ(m.Q_ff, w.Q_ff);  // the FB phase leaves the FF weights
  const auto f = s::moved(w, s::TuningPhase::Ff, {0, 1, 1});
  EXPECT_EQ(f.R, w.R);
  EXPECT_NEAR(f.R_ff(0, 0), 10, 1e-12);
}

TEST(SimTuning, TrainingSetRefusesTheTestCycleAndRepeats) {
  const empc::grids::Grid& grid = s::test::real_grid();
  const auto p =
      empc::engine::load_engine_parameters(empc::engine::default_engine_parameter_path());
  EXPECT_THROW(s::training_set({"steps", "whtc"}, grid, p, 1), empc::InputError);
  EXPECT_THROW(s::training_set({"steps", "steps"}, grid, p, 1), empc::InputError);
  EXPECT_THROW(s::training_set({"nope"}, grid, p, 1), empc::InputError);
  EXPECT_EQ(s::training_set(s::default_training_names(), grid, p, 1).size(), 6u);
}

TEST(SimScenario, RandomDriveIsSeededAndStaysOnTheFeasibleMap) {
  const empc::grids::Grid& grid = s::test::real_grid();
  const s::Scenario a = s::random_drive(grid, 7, 120, 0.02),
                    b = s::random_drive(grid, 7, 120, 0.02),
                    c = s::random_drive(grid, 8, 120, 0.02);
  ASSERT_EQ(a.size(), 6000u);
  EXPECT_EQ(a.n_e_rpm, b.n_e_rpm);
  EXPECT_EQ(a.fuel_mg, b.fuel_mg);
  EXPECT_NE(a.fuel_mg, c.fuel_mg);
  double lo = 1e9, hi = 0, f_hi = 0, cut = 0;
  for (std::size_t k = 0; k < a.size(); ++k) {
    lo = std::min(lo, a.n_e_rpm[k]);
    hi = std::max(hi, a.n_e_rpm[k]);
    f_hi = std::max(f_hi, a.fuel_mg[k]);
    if (a.fuel_mg[k] == 0) cut += a.dt_s;
    EXPECT_GE(a.n_e_rpm[k], grid.n_e_rpm.front() - 1e-9);
    EXPECT_LE(a.n_e_rpm[k], grid.n_e_rpm.back() + 1e-9);
    EXPECT_LE(
        a.fuel_mg[k],
        *std::max_element(grid.full_load_fuel_mg.begin(), grid.full_load_fuel_mg.end()) + 1e-9);
  }
  // it covers the map, not one corner of it
  EXPECT_GT(hi - lo, 0.5 * (grid.n_e_rpm.back() - grid.n_e_rpm.front()));
  EXPECT_GT(f_hi, 0.5 * grid.fuel_mg.back());
  EXPECT_LT(cut, 0.3 * a.duration_s());
  EXPECT_THROW(s::make_scenario("random",
                                empc::engine::load_engine_parameters(
                                    empc::engine::default_engine_parameter_path()),
                                {}, 0.02),
               empc::InputError);  // no grid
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

TEST(CompileStudy, TableHasEveryDesignWithBothClosedLoopCosts) {
  // `empc compile --study` (#6): per design the mpQP's size, regions, tree and bytes, and the
  // closed-loop cost against the unblocked online MPC on the LPV plant and on the engine.
  const fs::path dir = temp_dir("compile_study");
  const s::test::CommandResult r =
      run_empc("compile " + quoted(s::test::real_grid_file()) +
               " --study --horizon 10 --study-max-blocks 2 --study-time-limit 30 --json "
               "--study-output " +
               quoted(dir / "study.md"));
  ASSERT_EQ(r.code, 0) << r.out;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j.at("designs").size(), 4u);  // 1 and 2 blocks, two sets of constrained steps
  EXPECT_GT(j.at("engine_unblocked").at("e_p_im_bar").get<double>(), 0.0);
  for (const nlohmann::json& d : j.at("designs")) {
    SCOPED_TRACE(d.at("design").get<std::string>());
    EXPECT_GT(d.at("regions").get<int>(), 0);
    EXPECT_GE(d.at("regions").get<int>(), d.at("unique_laws").get<int>());
    EXPECT_TRUE(std::isfinite(d.at("relative_cost").get<double>()));
    EXPECT_TRUE(std::isfinite(d.at("engine_relative_cost").get<double>()));
    EXPECT_EQ(d.at("failures").get<int>(), 0);
  }
  // a second move block gives the MPC more freedom: more regions than one block, same steps
  EXPECT_GT(j["designs"][1]["regions"].get<int>(), j["designs"][0]["regions"].get<int>());
  const std::string md = empc::read_file(dir / "study.md");
  EXPECT_NE(md.find("blocks 1,2 / steps 1,10"), std::string::npos) << md;
  fs::remove_all(dir);
}

namespace {

nlohmann::json study_of(double ep, double ex, double dp_lut, double dx_lut, double dp_mpc,
                        double dx_mpc, double travel, double smoke) {
  auto scheme = [&](const char* name, double dp, double dx) {
    return nlohmann::json{{"scheme", name},
                          {"e_p_im_bar", ep * (1 + dp / 100)},
                          {"e_x_egr", ex * (1 + dx / 100)},
                          {"d_e_p_im_pct", dp},
                          {"d_e_x_egr_pct", dx},
                          {"travel_egr_pct", travel},
                          {"travel_vgt_pct", travel},
                          {"smoke_s", smoke}};
  };
  return {
      {"schemes",
       {scheme("fb", 0, 0), scheme("lut-ff", dp_lut, dx_lut), scheme("mpc-ff", dp_mpc, dx_mpc)}}};
}

}  // namespace

TEST(SimVerdict, GoalsAreCheckedAgainstTheReferenceAndThePapersGains) {
  const s::VerdictInput ref{"ref", study_of(0.10, 0.05, -5, -5, -6, -6, 1000, 10), "ref.json"};
  // meets every goal: FB as good as the reference, the paper's gains, travel 1.2 x, 20 s smoke
  const s::Verdict good = s::make_verdict(
      {{"good", study_of(0.105, 0.052, -11, -20, -17, -30, 1200, 20), "good.json"}}, ref);
  EXPECT_TRUE(good.all_met()) << good.table;
  // each goal can fail on its own
  const s::Verdict bad =
      s::make_verdict({{"fb", study_of(0.12, 0.05, -11, -20, -17, -30, 1200, 20), "a"},
                       {"gain", study_of(0.10, 0.05, -11, -18, -17, -30, 1200, 20), "b"},
                       {"travel", study_of(0.10, 0.05, -11, -20, -17, -30, 1600, 20), "c"},
                       {"smoke", study_of(0.10, 0.05, -11, -20, -17, -30, 1200, 31), "d"}},
                      ref);
  EXPECT_FALSE(bad.all_met());
  std::map<std::string, int> failed;
  for (const s::GoalCheck& c : bad.checks)
    if (!c.met) ++failed[c.label];
  EXPECT_EQ(failed["fb"], 1);
  EXPECT_EQ(failed["gain"], 1);
  EXPECT_EQ(failed["travel"], 3);  // all three schemes
  EXPECT_EQ(failed["smoke"], 3);
  // a study without a scheme is an error naming its file
  nlohmann::json broken = study_of(0.1, 0.05, 0, 0, 0, 0, 1, 1);
  broken["schemes"].erase(2);
  try {
    s::make_verdict({{"x", broken, "broken.json"}}, ref);
    FAIL();
  } catch (const empc::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("broken.json"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("mpc-ff"), std::string::npos);
  }
}

TEST(SimTuning, BlocksOptionIsValidatedLikeTheCompilers) {
  const fs::path dir = temp_dir("tune_blocks");
  const std::string grid = "'" + s::test::real_grid_file().string() + "'";
  const auto r = s::test::run_empc(
      "study --tune --grid " + grid + " --blocks 0 --quiet -o '" + dir.string() + "'", true);
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.out.find("--blocks"), std::string::npos) << r.out;
}
