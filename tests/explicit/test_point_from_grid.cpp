// From grid points to PointModels: the grid's values arrive unchanged, Theta is grid-wide and
// holds every point's steady state, and a bad tuning variant names the point.
#include <gtest/gtest.h>

#include "common/error.hpp"
#include "explicit/formulate/mpc_mpqp.hpp"
#include "explicit/formulate/point_from_grid.hpp"
#include "explicit/formulate/theta_box.hpp"
#include "point_fixture.hpp"

using namespace empc::expl;
namespace g = empc::grids;

namespace {

// A 3-point grid built from the formulation fixture, the operating point shifted per point.
g::Grid small_grid() {
  const PointModel base = empc::test::test_point();
  g::Grid grid;
  g::TuningRegion region;
  region.name = "mid";
  region.weights.Q_e = base.fb.Qe;
  region.weights.R = base.fb.R;
  region.weights.Q_ff = base.ff.Q;
  region.weights.R_ff = base.ff.R;
  grid.regions.push_back(region);
  for (int k = 0; k < 3; ++k) {
    g::GridPoint p;
    p.i = k;
    p.j = 2 * k;
    p.n_e_rpm = 1000 + 250 * k;
    p.fuel_mg = 60 + 30 * k;
    p.feasible = k < 2;  // the last one carries values, as above the full-load curve
    p.A = base.A;
    p.B = base.B * (1.0 + 0.1 * k);
    p.x_ss = base.x_ss + Eigen::Vector2d(0.4 * k, -0.05 * k);
    p.r = p.x_ss;
    p.u_ss = base.u_ss + Eigen::Vector2d(5.0 * k, -4.0 * k);
    p.C = base.C;
    p.d = base.d;
    p.tuning.push_back({0, 0.0, 1.0});
    grid.points.push_back(p);
  }
  return grid;
}

}  // namespace

TEST(PointFromGrid, CarriesTheGridValuesAndBuildsBothMpqps) {
  const g::Grid grid = small_grid();
  const FormulationOptions opt;
  const PhysicalRanges r = grid_ranges(grid, opt);
  for (int k = 0; k < 2; ++k) {
    const PointModel m = point_model(grid, k, 0, opt);
    const g::GridPoint& p = grid.points[static_cast<size_t>(k)];
    EXPECT_EQ(m.A, p.A);
    EXPECT_EQ(m.B, p.B);
    EXPECT_EQ(m.u_ss, p.u_ss);
    EXPECT_EQ(m.fb.Qe, grid.regions[0].weights.Q_e);
    EXPECT_EQ(m.ff.R, grid.regions[0].weights.R_ff);
    EXPECT_EQ(m.ranges.x_lo, r.x_lo);
    EXPECT_TRUE((m.ranges.dx_max.array() > 0).all());
    // Every feasible point's steady state lies in this point's (grid-wide) box, strictly.
    for (const g::GridPoint& q : grid.points)
      if (q.feasible) {
        EXPECT_TRUE((q.x_ss.array() > r.x_lo.array()).all());
        EXPECT_TRUE((q.x_ss.array() < r.x_hi.array()).all());
      }
    const CondensedMpc fb = build_fb_mpqp(m), ff = build_ff_mpqp(m);
    // two moves per block and the slack
    EXPECT_EQ(fb.problem.n(), 2 * static_cast<int>(opt.design.blocking.lengths.size()) + 1);
    EXPECT_EQ(ff.problem.p(), 4);
    EXPECT_NE(fb.problem.name.find(std::to_string(static_cast<int>(p.n_e_rpm)) + " rpm"),
              std::string::npos);
  }
}

TEST(PointFromGrid, AMissingTuningVariantNamesThePoint) {
  const g::Grid grid = small_grid();
  try {
    point_model(grid, 1, 3, FormulationOptions());
    FAIL() << "no error";
  } catch (const empc::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("point (1, 2) 1250 rpm 90 mg"), std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("key 'tuning'"), std::string::npos);
  }
}
