// The whole grid built from the linear test plant: identification at every feasible point,
// carried infeasible points, the file round trip and the LPV interpolation.
#include <gtest/gtest.h>

#include <cmath>

#include "common/error.hpp"
#include "grids/grid_build.hpp"
#include "grids/lpv.hpp"
#include "test_plants.hpp"

namespace g = empc::grids;
using empc::grids::test::LinearTestPlant;

namespace {

const std::filesystem::path kDefault =
    std::filesystem::path(EMPC_SOURCE_DIR) / "data/config/grid.json";

g::GridConfig test_config() {
  g::GridConfig c = g::load_grid_config(kDefault);
  c.excitation.train_s = 30;  // the linear plant needs little data; keeps the test fast
  c.excitation.valid_s = 10;
  c.excitation.hold_max_s = 1.0;  // short records: short holds, so every channel moves
  // A full-load curve that cuts off the top-left corner, so some points are flagged.
  c.full_load_n_e_rpm = {500, 1000, 2000};
  c.full_load_fuel_mg = {130, 250, 250};
  return c;
}

const g::Grid& built() {
  static const g::Grid grid = [] {
    LinearTestPlant plant;
    g::BuildOptions o;
    o.quiet = true;
    o.threads = 2;
    o.engine = "linear test plant";
    return g::build_grid(test_config(), plant, plant, o);
  }();
  return grid;
}

// A point of the linear test plant in steady state at (speed, 100 mg, u_egr, u_vgt).
g::GridPoint steady_point(double n_e_rpm, double u_egr_pct, double u_vgt_pct) {
  g::GridPoint p;
  p.n_e_rpm = n_e_rpm;
  p.fuel_mg = 100;
  p.w_ss = 100;
  p.u_ss = Eigen::Vector2d(u_egr_pct, u_vgt_pct);
  g::PlantInputs in;
  in.n_e_rpm = n_e_rpm;
  in.u_delta_mg = 100;
  in.u_egr_pct = u_egr_pct;
  in.u_vgt_pct = u_vgt_pct;
  p.x_ss = LinearTestPlant::equilibrium(in);
  return p;
}

}  // namespace

TEST(GridBuild, IdentifiesTheTruePlantAtEveryFeasiblePoint) {
  const g::Grid& grid = built();
  ASSERT_EQ(grid.points.size(), 99u);
  int feasible = 0;
  for (const auto& p : grid.points) {
    if (!p.feasible) continue;
    ++feasible;
    EXPECT_LT((p.A - LinearTestPlant::A_of(p.n_e_rpm)).cwiseAbs().maxCoeff(), 1e-8)
        << p.i << "," << p.j;
    EXPECT_LT((p.B - LinearTestPlant::B_true()).cwiseAbs().maxCoeff(), 1e-9);
    EXPECT_GT(p.fit_free_p_im, 99.99);
    EXPECT_GT(p.fit_free_x_egr, 99.99);
    // The set-point is the plant's steady state at the feedforward.
    g::PlantInputs in;
    in.n_e_rpm = p.n_e_rpm;
    in.u_delta_mg = p.fuel_mg;
    in.u_egr_pct = p.u_ss(0);
    in.u_vgt_pct = p.u_ss(1);
    EXPECT_LT((LinearTestPlant::equilibrium(in) - p.x_ss).norm(), 1e-9);
    EXPECT_EQ(p.r, p.x_ss);
    // The smoke limit is met at the set-point with the calibration margin.
    EXPECT_GE(p.d(0) - p.C.row(0).dot(p.x_ss), 1.45 - 1.2 - 1e-3);
    EXPECT_FALSE(p.tuning.empty());
  }
  // Points above 130 mg at 500 rpm are above the test curve.
  EXPECT_LT(feasible, 99);
  EXPECT_GT(feasible, 80);
}

TEST(GridBuild, InfeasiblePointsCarryTheNearestFeasiblePoint) {
  const g::Grid& grid = built();
  const g::GridPoint& top_left = grid.at(0, 10);  // 500 rpm, 250 mg
  ASSERT_FALSE(top_left.feasible);
  EXPECT_NE(top_left.note.find("full-load"), std::string::npos) << top_left.note;
  ASSERT_GE(top_left.carried_from, 0);
  const g::GridPoint& src = grid.points[static_cast<std::size_t>(top_left.carried_from)];
  EXPECT_TRUE(src.feasible);
  EXPECT_EQ(top_left.A, src.A);
  EXPECT_EQ(top_left.u_ss, src.u_ss);
  // Nearest: no feasible point is closer in grid indices.
  const long d_src = (src.i - 0) * (src.i - 0) + (src.j - 10) * (src.j - 10);
  for (const auto& q : grid.points) {
    if (q.feasible) {
      EXPECT_GE(q.i * q.i + (q.j - 10) * (q.j - 10), d_src);
    }
  }
}

TEST(GridBuild, FileRoundTripKeepsEveryValue) {
  const g::Grid& grid = built();
  const auto path = std::filesystem::temp_directory_path() / "empc_test_grid_roundtrip.json";
  g::save_grid(grid, path);
  const g::Grid back = g::load_grid(path);
  std::filesystem::remove(path);
  ASSERT_EQ(back.points.size(), grid.points.size());
  EXPECT_TRUE(back.warnings.empty());
  for (std::size_t k = 0; k < grid.points.size(); ++k) {
    const auto &a = grid.points[k], &b = back.points[k];
    EXPECT_EQ(a.feasible, b.feasible);
    EXPECT_EQ(a.carried_from, b.carried_from);
    EXPECT_EQ(a.A, b.A);
    EXPECT_EQ(a.B, b.B);
    EXPECT_EQ(a.B_f, b.B_f);
    EXPECT_EQ(a.x_ss, b.x_ss);
    EXPECT_EQ(a.u_ss, b.u_ss);
    EXPECT_EQ(a.C, b.C);
    EXPECT_EQ(a.d, b.d);
    EXPECT_EQ(a.tuning.size(), b.tuning.size());
    EXPECT_EQ(a.fit_free_x_egr, b.fit_free_x_egr);
  }
  EXPECT_EQ(back.limit_names, grid.limit_names);
  EXPECT_EQ(back.regions.size(), 7u);
}

TEST(Lpv, ExactAtNodesLinearAlongEdgesClampedOutside) {
  const g::Grid& grid = built();
  for (const auto& p : grid.points) {
    const g::LpvPoint m = g::interpolate(grid, p.n_e_rpm, p.fuel_mg);
    EXPECT_LT((m.A - p.A).cwiseAbs().maxCoeff(), 1e-14);
    EXPECT_LT((m.x_ss - p.x_ss).cwiseAbs().maxCoeff(), 1e-14);
    EXPECT_LT((m.d - p.d).cwiseAbs().maxCoeff(), 1e-13);
  }
  // Along a speed edge at a fixed fuel node, every entry is linear in speed.
  const auto& a = grid.at(3, 4);
  const auto& b = grid.at(4, 4);
  for (double t : {0.25, 0.5, 0.8}) {
    const double n = a.n_e_rpm + t * (b.n_e_rpm - a.n_e_rpm);
    const g::LpvPoint m = g::interpolate(grid, n, a.fuel_mg);
    EXPECT_LT((m.A - ((1 - t) * a.A + t * b.A)).cwiseAbs().maxCoeff(), 1e-14);
    EXPECT_LT((m.u_ss - ((1 - t) * a.u_ss + t * b.u_ss)).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_LT((m.C - ((1 - t) * a.C + t * b.C)).cwiseAbs().maxCoeff(), 1e-14);
  }
  // Beyond the grid: the edge's value, flagged as clamped.
  const g::LpvPoint out = g::interpolate(grid, 3000, 5);
  EXPECT_TRUE(out.cell.clamped);
  EXPECT_LT((out.A - grid.at(8, 0).A).cwiseAbs().maxCoeff(), 1e-14);
}

TEST(GridBuild, IdentifyPointWarnsAboutUnexcitedChannels) {
  LinearTestPlant plant;
  g::GridConfig c = test_config();
  c.excitation.amp_fuel_rel = 0;  // fuel never moves: B_f cannot be identified
  g::GridPoint p = steady_point(1500, 40, 50);
  g::identify_point(p, plant, c);
  EXPECT_EQ(p.rank, 4);
  ASSERT_FALSE(p.warnings.empty());
  EXPECT_NE(p.warnings[0].find("rank"), std::string::npos);
  EXPECT_EQ(p.B_f, Eigen::Vector2d::Zero());
  // The rest of the model is still the true one.
  EXPECT_LT((p.A - LinearTestPlant::A_of(1500)).cwiseAbs().maxCoeff(), 1e-8);
}

TEST(GridBuild, IdentifyPointWithTheGainPriorKeepsTheTrueModelOfALinearPlant) {
  // A linear plant's secant gain is its true static gain, so the prior agrees with the data and
  // the identified model must still be the true one; the VGT sits on its 20 % limit, so the
  // excitation and the secant are one-sided there.
  LinearTestPlant plant;
  g::GridConfig c = test_config();
  c.excitation.gain_prior_weight = 0.25;
  g::GridPoint p = steady_point(900, 40, 20);
  g::identify_point(p, plant, c);
  EXPECT_EQ(p.rank, 5);
  EXPECT_LT((p.A - LinearTestPlant::A_of(900)).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_LT((p.B - LinearTestPlant::B_true()).cwiseAbs().maxCoeff(), 1e-7);
  EXPECT_LT((p.B_f - LinearTestPlant::Bf_true()).cwiseAbs().maxCoeff(), 1e-7);
  EXPECT_GT(p.fit_free_p_im, 99.9);
  EXPECT_GT(p.fit_free_x_egr, 99.9);
}
