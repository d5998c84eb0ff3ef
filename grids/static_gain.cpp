#include "grids/static_gain.hpp"

#include <algorithm>

#include "grids/tolerances.hpp"

namespace empc::grids {

namespace {

Eigen::Vector2d steady_x(Plant& plant, double n_e_rpm, const Eigen::Vector3d& v) {
  PlantInputs in;
  in.n_e_rpm = n_e_rpm;
  in.u_egr_pct = v(0);
  in.u_vgt_pct = v(1);
  in.u_delta_mg = v(2);
  plant.reset(in);
  const PlantOutputs y = plant.outputs();
  return {y.p_im_Pa / 1e5, y.x_egr};
}

}  // namespace

StaticGain measure_static_gain(Plant& plant, double n_e_rpm, const Eigen::Vector2d& u_ss,
                               double w_ss, const Eigen::Vector3d& amp, const Eigen::Vector2d& u_lo,
                               const Eigen::Vector2d& u_hi, double fuel_hi) {
  const Eigen::Vector3d v0(u_ss(0), u_ss(1), w_ss);
  const Eigen::Vector3d lo(u_lo(0), u_lo(1), 0.0), hi(u_hi(0), u_hi(1), fuel_hi);
  StaticGain g;
  for (int j = 0; j < 3; ++j) {
    if (!(amp(j) > 0)) continue;
    // The same range the excitation covers: +-amp, or one side only where the other is outside
    // the limits (make_excitation mirrors the level there).
    const double a = v0(j) - amp(j), b = v0(j) + amp(j);
    const bool lo_ok = a >= lo(j) - tol::kOnLimit, hi_ok = b <= hi(j) + tol::kOnLimit;
    double left = lo_ok ? a : v0(j), right = hi_ok ? b : v0(j);
    if (!lo_ok && !hi_ok) {
      left = std::max(a, lo(j));
      right = std::min(b, hi(j));
    }
    if (!(right > left)) continue;
    Eigen::Vector3d vl = v0, vr = v0;
    vl(j) = left;
    vr(j) = right;
    const Eigen::Vector2d xl = steady_x(plant, n_e_rpm, vl), xr = steady_x(plant, n_e_rpm, vr);
    g.solves += 2;
    g.G.col(j) = (xr - xl) / (right - left);
    g.step(j) = right - left;
  }
  return g;
}

}  // namespace empc::grids
