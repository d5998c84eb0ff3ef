#pragma once
// A grid point shaped like the engine's (p_im in bar, x_egr fraction, inputs in percent) for the
// formulation tests: a stable, coupled 2 x 2 LPV model with a non-singular DC gain.
#include "explicit/formulate/point_model.hpp"

namespace empc::test {

inline expl::PointModel test_point() {
  expl::PointModel m;
  m.name = "node (3, 7)";
  m.A << 0.90, 0.04, -0.03, 0.86;
  m.B << -0.0020, -0.0090, 0.0030, 0.0008;
  m.x_ss << 1.6, 0.22;
  m.u_ss << 40.0, 60.0;
  m.u_min << 0.0, 20.0;
  m.u_max << 100.0, 100.0;
  m.ranges.x_lo << 1.0, 0.0;
  m.ranges.x_hi << 3.2, 0.45;
  m.ranges.r_lo << 1.0, 0.0;
  m.ranges.r_hi << 3.0, 0.40;
  m.ranges.dx_max << 0.15, 0.05;
  expl::set_state_box(m, Eigen::Vector2d(1.05, 0.0), Eigen::Vector2d(3.0, 0.42));
  m.fb.Qe = Eigen::Vector2d(20.0, 200.0).asDiagonal();
  m.fb.R = Eigen::Vector2d(2e-4, 1e-4).asDiagonal();
  m.fb.mu = 1e3;
  m.ff.Q = Eigen::Vector2d(10.0, 100.0).asDiagonal();
  m.ff.R = Eigen::Vector2d(1e-4, 1e-4).asDiagonal();
  m.ff.mu = 1e3;
  m.design.N = 50;
  m.design.blocking.lengths = {1, 2, 4};
  m.design.constrained_steps = {1, 2, 5, 10, 25, 50};
  return m;
}

}  // namespace empc::test
