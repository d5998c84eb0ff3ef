#include "explicit/formulate/point_from_grid.hpp"

#include <cmath>

#include "common/error.hpp"
#include "explicit/formulate/theta_box.hpp"

namespace empc::expl {

PhysicalRanges grid_ranges(const grids::Grid& grid, const FormulationOptions& o) {
  Eigen::Vector2d x_lo = Eigen::Vector2d::Constant(INFINITY), x_hi = -x_lo;
  Eigen::Vector2d r_lo = x_lo, r_hi = x_hi;
  for (const grids::GridPoint& p : grid.points) {
    if (!p.feasible) continue;
    x_lo = x_lo.cwiseMin(p.x_ss);
    x_hi = x_hi.cwiseMax(p.x_ss);
    r_lo = r_lo.cwiseMin(p.r);
    r_hi = r_hi.cwiseMax(p.r);
  }
  if (!x_lo.allFinite())
    throw InputError("grid: key 'points': expected at least one feasible point");
  const Eigen::Vector2d span = (x_hi - x_lo).cwiseMax(Eigen::Vector2d(0.1, 0.02));
  PhysicalRanges r;
  r.x_lo = x_lo - o.envelope_margin * span;
  r.x_hi = x_hi + o.envelope_margin * span;
  r.x_lo(1) = std::max(r.x_lo(1), 0.0);  // an EGR fraction
  r.x_hi(1) = std::min(r.x_hi(1), 1.0);
  r.r_lo = r_lo;
  r.r_hi = r_hi;
  r.dx_max = o.dx_max;
  r.ubar_margin = o.ubar_margin;
  return r;
}

PointModel point_model(const grids::Grid& grid, int index, int variant,
                       const FormulationOptions& o) {
  if (index < 0 || index >= static_cast<int>(grid.points.size()))
    throw InputError("grid: key 'points': expected a point index below " +
                     std::to_string(grid.points.size()) + ", got " + std::to_string(index));
  const grids::GridPoint& g = grid.points[static_cast<size_t>(index)];
  PointModel m;
  m.name = "(" + std::to_string(g.i) + ", " + std::to_string(g.j) + ") " +
           std::to_string(static_cast<int>(g.n_e_rpm)) + " rpm " +
           std::to_string(static_cast<int>(g.fuel_mg)) + " mg v" + std::to_string(variant);
  if (variant < 0 || variant >= static_cast<int>(g.tuning.size()))
    throw InputError("point " + m.name + ": key 'tuning': expected variant " +
                     std::to_string(variant) + " among the point's " +
                     std::to_string(g.tuning.size()) + " tuning variants");
  const int region = g.tuning[static_cast<size_t>(variant)].region;
  if (region < 0 || region >= static_cast<int>(grid.regions.size()))
    throw InputError("point " + m.name + ": key 'tuning': expected a region index below " +
                     std::to_string(grid.regions.size()));
  const grids::TuningWeights& w = grid.regions[static_cast<size_t>(region)].weights;
  m.A = g.A;
  m.B = g.B;
  m.x_ss = g.x_ss;
  m.u_ss = g.u_ss;
  m.u_min = g.u_min;
  m.u_max = g.u_max;
  m.C = g.C.size() ? g.C : Eigen::MatrixXd::Zero(0, 2);
  m.d = g.d.size() ? g.d : Eigen::VectorXd::Zero(0);
  m.fb.Qe = w.Q_e;
  m.fb.R = w.R;
  m.fb.mu = o.mu_fb;
  m.ff.Q = w.Q_ff;
  m.ff.R = w.R_ff;
  m.ff.mu = o.mu_ff;
  m.design = o.design;
  m.ranges = grid_ranges(grid, o);
  const Eigen::Vector2d derived = dx_max_from_model(m);
  for (int k = 0; k < 2; ++k)
    if (!(m.ranges.dx_max(k) > 0)) m.ranges.dx_max(k) = derived(k);
  return m;
}

}  // namespace empc::expl
