// The oscillation detector on synthetic traces, and the limit-cycle check (library and
// `empc limit-cycles`) on one node of the real grid with blobs of the unconstrained laws.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "common/atomic_file.hpp"
#include "common/error.hpp"
#include "explicit/blob/blob_writer.hpp"
#include "grids/grid_config.hpp"
#include "sim_test_support.hpp"
#include "tools/engine/engine_parameters.hpp"
#include "tools/sim/limit_cycles.hpp"
#include "tools/sim/metrics.hpp"
#include "tools/sim/oscillation.hpp"

namespace fs = std::filesystem;
namespace s = empc::sim;

namespace {

constexpr double kDt = 0.02;
const Eigen::Vector2d kRange(100, 80);  // the shipped actuators' travel: EGR 0-100, VGT 20-100

// `seconds` of samples; the set-point p_im is r_of(t), the commands u_of(t).
template <class R, class U>
s::Trace synthetic(double seconds, R r_of, U u_of) {
  s::Trace t;
  const auto n = static_cast<std::size_t>(std::lround(seconds / kDt));
  for (std::size_t k = 0; k < n; ++k) {
    const double time = kDt * static_cast<double>(k);
    const Eigen::Vector2d u = u_of(time);
    t.rows.push_back(s::TraceRow{time, 1500, 80, r_of(time), 0.1, 1.5e5, 0.1, u[0], u[1], 0, 0, 1.5,
                                 2e5, 0, 30});
  }
  return t;
}

double still(double) {
  return 1.5e5;
}

Eigen::Vector2d sines(double t, double a_egr, double a_vgt) {
  return {50 + a_egr * std::sin(2 * M_PI * 2 * t), 40 + a_vgt * std::sin(2 * M_PI * 3 * t)};
}

}  // namespace

TEST(Oscillation, ASineIsFoundAtItsAmplitude) {
  // EGR +-2 points at 2 Hz (2 % of 100), VGT +-0.8 points at 3 Hz (1 % of 80)
  const s::Trace t = synthetic(10, still, [](double time) { return sines(time, 2, 0.8); });
  const s::Oscillation o = s::measure_oscillation(t, kDt, kRange);
  EXPECT_NEAR(o.egr_pct, 2.0, 0.06);
  EXPECT_NEAR(o.vgt_pct, 1.0, 0.03);
  // judged from 3 s to half a window before the end
  EXPECT_NEAR(o.judged_s, 10 - 3 - 0.5, 2 * kDt);
}

TEST(Oscillation, ACalmSettlingTraceGivesAboutZero) {
  // a step response settling with a 0.5 s time constant from 10 points away, no oscillation
  const s::Trace t = synthetic(10, still, [](double time) {
    const double e = std::exp(-time / 0.5);
    return Eigen::Vector2d(30 + 10 * e, 60 - 10 * e);
  });
  const s::Oscillation o = s::measure_oscillation(t, kDt, kRange);
  EXPECT_LT(o.egr_pct, 0.01);
  EXPECT_LT(o.vgt_pct, 0.01);
  EXPECT_GT(o.judged_s, 6);
}

TEST(Oscillation, NothingIsJudgedBeforeThreeSecondsOfStillness) {
  // the set-point moves every 2 s: never judged, whatever u does
  const auto stepping = [](double time) { return 1.5e5 + 0.02e5 * std::floor(time / 2); };
  const s::Trace moving = synthetic(10, stepping, [](double time) { return sines(time, 5, 5); });
  const s::Oscillation none = s::measure_oscillation(moving, kDt, kRange);
  EXPECT_EQ(none.judged_s, 0);
  EXPECT_TRUE(std::isnan(none.egr_pct) && std::isnan(none.vgt_pct));
  // one step at 2 s, then still; u swings until `until` s: seen only if it lasts past 2 + 3 s
  const auto one_step = [](double time) { return time < 2 ? 1.5e5 : 1.52e5; };
  const auto swinging_until = [](double until) {
    return [until](double time) { return time < until ? sines(time, 3, 3) : sines(0, 0, 0); };
  };
  const s::Oscillation before =
      s::measure_oscillation(synthetic(10, one_step, swinging_until(4.4)), kDt, kRange);
  EXPECT_LT(before.max_pct(), 1e-9);
  const s::Oscillation after =
      s::measure_oscillation(synthetic(10, one_step, swinging_until(6.5)), kDt, kRange);
  EXPECT_GT(after.egr_pct, 2.5);
  // a moving operating point counts as well: a fuel ramp over the whole trace
  s::Trace ramp = synthetic(10, still, [](double time) { return sines(time, 5, 5); });
  for (s::TraceRow& r : ramp.rows) r.u_delta_mg = 50 + r.t_s;
  EXPECT_EQ(s::measure_oscillation(ramp, kDt, kRange).judged_s, 0);
}

TEST(Oscillation, StudyMetricsCarryTravelPerSecondAndTheOscillation) {
  const s::Trace t = synthetic(10, still, [](double time) { return sines(time, 2, 0.8); });
  const s::RunMetrics m = s::run_metrics(t, s::EngineLimits{}, kDt, 100, kRange);
  EXPECT_NEAR(m.travel_egr_pct_per_s, m.travel_egr_pct / 10, 1e-9);
  // a 2 Hz sine of amplitude 2 travels 4 * 2 * 2 = 16 points per second (less the sampling)
  EXPECT_NEAR(m.travel_egr_pct_per_s, 16, 0.5);
  EXPECT_NEAR(m.osc_egr_pct, 2.0, 0.06);
  const nlohmann::json j = s::metrics_json(m);
  EXPECT_TRUE(j.contains("travel_vgt_pct") && j.contains("travel_vgt_pct_per_s"));
  EXPECT_NEAR(j.at("osc_vgt_pct").get<double>(), 1.0, 0.03);
}

TEST(LimitCycles, StepsAreScaledToWhatTheNodeCanReach) {
  // A = 0, so the static gain is B: closing the VGT 1 point raises p_im 0.01 bar, opening the
  // EGR valve 1 point raises x_egr 0.004. The VGT sits 4 points above its stop (3 beyond the
  // margin), x_egr 0.005 above 0.
  empc::grids::GridPoint p;
  p.A.setZero();
  p.B << 0, -0.01, 0.004, 0;
  p.u_ss = Eigen::Vector2d(50, 24);
  p.r = Eigen::Vector2d(1.5, 0.005);
  p.C = Eigen::MatrixXd::Zero(0, 2);
  p.d = Eigen::VectorXd::Zero(0);
  EXPECT_DOUBLE_EQ(s::reachable_step(p, {0.03, 0}).scale, 1.0);  // 3 points of VGT closing
  const s::ReachableStep big = s::reachable_step(p, {0.06, 0});  // 6 points: half of it
  EXPECT_NEAR(big.scale, 0.5, 1e-12);
  EXPECT_NEAR(big.offset[0], 0.03, 1e-12);
  EXPECT_NEAR(s::reachable_step(p, {0, -0.015}).scale, 1.0 / 3, 1e-12);  // x_egr stays >= 0
  p.r[1] = 0.001;
  const s::ReachableStep none = s::reachable_step(p, {0, -0.015});  // a fifteenth: left out
  EXPECT_EQ(none.scale, 0);
  EXPECT_EQ(none.offset, Eigen::Vector2d::Zero());
  // a state limit x_egr <= 0.3 caps a step up
  p.r[1] = 0.29;
  p.C = Eigen::RowVector2d(0, 1);
  p.d = Eigen::VectorXd::Constant(1, 0.3);
  EXPECT_NEAR(s::reachable_step(p, {0, 0.015}).scale, 0.01 / 0.015, 1e-9);
}

namespace {

// The node the closed-loop checks hold: 2000 rpm, 202 mg, the VGT mid-range (test_sim_loop.cpp).
constexpr int kNodeI = 8, kNodeJ = 8;
// R = r_scale I with Q_e = diag(100, 2500) (the hand-set weights before the tuning, independent
// of what the shipped config holds now): a loop that chatters, and one that settles.
constexpr double kAggressiveR = 0.1, kCalmR = 100;

// A float64 blob of the unconstrained laws (sim_test_support.hpp) of the real grid with every
// region's FB weights set as above, written to `dir`.
fs::path unconstrained_blob(double r_scale, const fs::path& dir) {
  empc::grids::Grid grid = s::test::real_grid();
  for (empc::grids::TuningRegion& region : grid.regions) {
    region.weights.Q_e = Eigen::Vector2d(100, 2500).asDiagonal();
    region.weights.R = r_scale * Eigen::Matrix2d::Identity();
  }
  const std::vector<std::uint8_t> blob = empc::expl::write_blob(
      s::test::unconstrained_table(s::build_online_grid(grid)), empc::expl::BlobScalar::Float64);
  const fs::path f = dir / ("r_x" + std::to_string(r_scale) + ".blob");
  empc::write_file_atomic(f, std::string(reinterpret_cast<const char*>(blob.data()), blob.size()));
  return f;
}

fs::path temp_dir(const std::string& name) {
  const fs::path d =
      fs::temp_directory_path() / ("empc_test_lc_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

}  // namespace

TEST(LimitCycles, AggressiveWeightsOscillateAndCalmWeightsDoNot) {
  // The one-block law with R = 0.1 I chatters on the engine (its actuator lags are not in the
  // LPV model, issue 16); with R = 100 I it settles.
  const fs::path dir = temp_dir("lib");
  const empc::engine::EngineParameters params =
      empc::engine::load_engine_parameters(empc::engine::default_engine_parameter_path());
  s::LimitCycleOptions o;
  o.nodes = {{kNodeI, kNodeJ}};
  o.quiet = true;
  for (const double r_scale : {kAggressiveR, kCalmR}) {
    SCOPED_TRACE("R x" + std::to_string(r_scale));
    const fs::path blob = unconstrained_blob(r_scale, dir);
    const s::LimitCycleResult r = s::check_limit_cycles(
        s::test::real_grid(), s::read_blob_file(blob.string()), blob.string(), params, o);
    ASSERT_EQ(r.nodes.size(), 1u);
    const s::NodeCheck& c = r.nodes[0];
    EXPECT_EQ(c.i, kNodeI);
    // the warm-up segment runs first and is not judged: one judged hold, then the steps
    ASSERT_EQ(c.segments.size(), o.steps.size() + 1);
    EXPECT_EQ(c.trace.rows.size(),
              static_cast<std::size_t>((o.steps.size() + 1 + o.warmup_segments) * 10 / 0.02));
    for (const s::Oscillation& seg : c.segments) EXPECT_NEAR(seg.judged_s, 10 - 3 - 0.5, 0.05);
    ASSERT_EQ(c.steps.size(), o.steps.size());
    int taken = 0;
    for (std::size_t k = 0; k < c.steps.size(); ++k) {
      taken += c.steps[k].scale > 0;
      EXPECT_TRUE(c.steps[k].offset.isApprox(c.steps[k].scale * o.steps[k]) ||
                  c.steps[k].scale == 0);
    }
    EXPECT_GE(taken, 2) << "the node has authority for some of the steps";
    EXPECT_EQ(c.oscillates, r_scale == kAggressiveR)
        << "EGR " << c.egr_pct << " %, VGT " << c.vgt_pct << " %";
  }
  fs::remove_all(dir);
}

TEST(LimitCycles, CommandExitsOneOnlyWhenANodeOscillatesAndWritesTheReport) {
  const fs::path dir = temp_dir("cli");
  const std::string grid = "'" + s::test::real_grid_file().string() + "'";
  const std::string node = " --nodes '" + std::to_string(kNodeI) + "," + std::to_string(kNodeJ) +
                           "' --quiet --json --no-plot -o '";
  for (const double r_scale : {kAggressiveR, kCalmR}) {
    SCOPED_TRACE("R x" + std::to_string(r_scale));
    const fs::path out = dir / std::to_string(r_scale);
    const auto r = s::test::run_empc("limit-cycles --grid " + grid + " --blob '" +
                                     unconstrained_blob(r_scale, dir).string() + "'" + node +
                                     out.string() + "'");
    const bool aggressive = r_scale == kAggressiveR;
    EXPECT_EQ(r.code, aggressive ? 1 : 0) << r.out;
    const nlohmann::json j = nlohmann::json::parse(r.out);
    EXPECT_EQ(j.at("checked_nodes"), 1);
    EXPECT_EQ(j.at("oscillating_count"), aggressive ? 1 : 0);
    const nlohmann::json written =
        nlohmann::json::parse(empc::read_file(out / "limit_cycles.json"));
    EXPECT_EQ(written.at("oscillating_nodes"), j.at("oscillating_nodes"));
    EXPECT_TRUE(fs::exists(out / "limit_cycles.md"));
    EXPECT_TRUE(fs::exists(out / "limit_cycles_worst.csv"));
  }
  // a node outside the grid is named as the option's fault
  const auto bad = s::test::run_empc("limit-cycles --grid " + grid + " --blob '" +
                                         unconstrained_blob(kCalmR, dir).string() +
                                         "' --nodes '3,40' -o '" + dir.string() + "'",
                                     true);
  EXPECT_EQ(bad.code, 1);
  EXPECT_NE(bad.out.find("--nodes"), std::string::npos) << bad.out;
  fs::remove_all(dir);
}

TEST(LimitCycles, RobustnessChecksEveryStudyEngineVariantIntoItsOwnFolder) {
  // the aggressive law oscillates on the nominal engine and on each variant; the summary counts
  // every one, the study's nine parameter cases get a folder each, and the status is 1
  const fs::path dir = temp_dir("robust");
  const std::string grid = "'" + s::test::real_grid_file().string() + "'";
  const auto r = s::test::run_empc(
      "limit-cycles --grid " + grid + " --blob '" + unconstrained_blob(kAggressiveR, dir).string() +
      "' --nodes '" + std::to_string(kNodeI) + "," + std::to_string(kNodeJ) +
      "' --robustness --quiet --json --no-plot -o '" + (dir / "out").string() + "'");
  EXPECT_EQ(r.code, 1) << r.out;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j.at("cases").size(), 10u);  // nominal + the study's cases without the noise one
  EXPECT_EQ(j.at("cases")[0].at("engine"), "nominal");
  int listed = 0;
  for (const nlohmann::json& c : j.at("cases")) {
    listed += c.at("result").at("oscillating_count").get<int>();
    EXPECT_TRUE(fs::exists(dir / "out" / c.at("folder").get<std::string>() / "limit_cycles.json"))
        << c.at("folder");
  }
  EXPECT_EQ(j.at("oscillating"), listed);
  EXPECT_GE(listed, 9) << "the chattering law chatters on (almost) every engine";
  const std::string md = empc::read_file(dir / "out" / "robustness.md");
  EXPECT_NE(md.find("eta_tmmax -10%"), std::string::npos);
  EXPECT_NE(md.find("all +10%"), std::string::npos);
  fs::remove_all(dir);
}

TEST(LimitCycles, ShippedCalibrationKeepsTheSetPointsOffTheMpcsOwnLimits) {
  // The two causes of the full-load limit cycles (docs/tuning.md): a p_im set-point on or above
  // the p_im limit the MPC enforces, and a valve a point or two off its stop for a negligible
  // EGR rate. Every feasible point of the real grid keeps p_im_margin_bar below the limit, and
  // no point asks for an EGR rate in (0, x_egr_min) from an open valve.
  const empc::grids::GridConfig c = empc::grids::load_grid_config(
      std::filesystem::path(EMPC_SOURCE_DIR) / "data" / "config" / "grid.json");
  ASSERT_GT(c.calibration.x_egr_min, 0);
  const double p_cap = c.limits.p_im_max_bar - c.calibration.p_im_margin_bar;
  constexpr double kSolverSlackBar = 1e-3;  // COBYLA's feasibility tolerance, in bar
  int shut = 0;
  for (const empc::grids::GridPoint& p : s::test::real_grid().points) {
    if (!p.feasible) continue;
    EXPECT_LE(p.r[0], p_cap + kSolverSlackBar) << "point (" << p.i << "," << p.j << ")";
    if (p.r[1] < c.calibration.x_egr_min) {
      EXPECT_LT(p.u_ss[0], p.u_min[0] + 0.5) << "point (" << p.i << "," << p.j << ")";
      ++shut;
    }
  }
  // (1,10), 688 rpm 250 mg, is one of them (it limit-cycled with its valve at 1.8 %)
  EXPECT_GT(shut, 0);
  const empc::grids::GridPoint& q = s::test::real_grid().at(1, 10);
  ASSERT_TRUE(q.feasible);
  EXPECT_LT(q.u_ss[0], 1e-3);
}
