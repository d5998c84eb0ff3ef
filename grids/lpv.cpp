#include "grids/lpv.hpp"

namespace empc::grids {

LpvPoint interpolate(const Grid& grid, double n_e_rpm, double fuel_mg) {
  LpvPoint out;
  out.cell = bilinear_cell(grid.n_e_rpm, grid.fuel_mg, n_e_rpm, fuel_mg);
  const int ci[4] = {out.cell.i, out.cell.i + 1, out.cell.i, out.cell.i + 1};
  const int cj[4] = {out.cell.j, out.cell.j, out.cell.j + 1, out.cell.j + 1};
  const GridPoint& p0 = grid.at(ci[0], cj[0]);
  out.A.setZero();
  out.B.setZero();
  out.B_f.setZero();
  out.x_ss.setZero();
  out.u_ss.setZero();
  out.r.setZero();
  out.C = Eigen::MatrixXd::Zero(p0.C.rows(), p0.C.cols());
  out.d = Eigen::VectorXd::Zero(p0.d.size());
  out.u_min.setZero();
  out.u_max.setZero();
  for (int c = 0; c < 4; ++c) {
    const double w = out.cell.w[static_cast<std::size_t>(c)];
    const GridPoint& p = grid.at(ci[c], cj[c]);
    out.A += w * p.A;
    out.B += w * p.B;
    out.B_f += w * p.B_f;
    out.x_ss += w * p.x_ss;
    out.u_ss += w * p.u_ss;
    out.r += w * p.r;
    out.w_ss += w * p.w_ss;
    out.C += w * p.C;
    out.d += w * p.d;
    out.u_min += w * p.u_min;
    out.u_max += w * p.u_max;
  }
  return out;
}

}  // namespace empc::grids
