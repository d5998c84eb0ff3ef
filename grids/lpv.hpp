#pragma once
// The LPV model over rho = (n_e, fuel): every per-point quantity blended bilinearly from the four
// corners of rho's grid cell, rho clamped onto the grid at its edges (grids/bilinear.hpp). Exact
// at the nodes, linear along the cell edges.
#include <Eigen/Dense>

#include "grids/bilinear.hpp"
#include "grids/grid.hpp"

namespace empc::grids {

struct LpvPoint {
  Eigen::Matrix2d A, B;
  Eigen::Vector2d B_f, x_ss, u_ss, r;
  double w_ss = 0;
  Eigen::MatrixXd C;
  Eigen::VectorXd d;
  Eigen::Vector2d u_min, u_max;
  BilinearCell cell;  // where rho fell, with the weights used
};

LpvPoint interpolate(const Grid& grid, double n_e_rpm, double fuel_mg);

}  // namespace empc::grids
