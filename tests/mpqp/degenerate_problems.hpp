#pragma once
// Hand-made degenerate mpQPs of the solver tests.
#include "mpqp/problem.hpp"

namespace empc::mpqp::test {

// z in R^2 tracks theta (unconstrained optimum z = theta) under a box corner cut by a constraint
// through the corner (three rows active at one point: LICQ fails there; the cut is weakly active
// along the corner's regions), duplicated and scaled copies of rows, and redundant rows.
inline Problem degenerate_corner() {
  Problem P;
  P.H = Eigen::Matrix2d{{1.0, 0.2}, {0.2, 1.0}};
  P.f = Eigen::Vector2d::Zero();
  P.F = -P.H;  // z* = theta without constraints
  P.A.resize(9, 2);
  P.b.resize(9);
  P.A << 1, 0,  //  z1 <= 1
      0, 1,     //  z2 <= 1
      1, 1,     //  z1 + z2 <= 2: through the corner (1, 1)
      1, 0,     //  duplicate of row 0
      2, 0,     //  scaled duplicate of row 0
      -1, 0,    //  -z1 <= 1
      0, -1,    //  -z2 <= 1
      1, 0,     //  z1 <= 5: never active in the box
      1, -1;    //  z1 - z2 <= 10: never active
  P.b << 1, 1, 2, 1, 2, 1, 1, 5, 10;
  P.B = Eigen::MatrixXd::Zero(9, 2);
  P.theta_lb = Eigen::Vector2d(-3, -3);
  P.theta_ub = Eigen::Vector2d(3, 3);
  P.name = "degenerate corner";
  return P;
}

}  // namespace empc::mpqp::test
