#include "tools/sim/online_grid.hpp"

#include <algorithm>
#include <string>

#include "common/error.hpp"
#include "explicit/theta_box.hpp"

namespace empc::sim {

VariantSlots variant_slots(const grids::GridPoint& p) {
  const std::string where = "grid point (" + std::to_string(p.i) + ", " + std::to_string(p.j) +
                            "): key 'tuning': expected ";
  if (p.tuning.empty()) throw InputError(where + "at least one tuning variant");
  if (p.tuning.size() > 2)
    throw InputError(where + "at most two tuning variants (the runtime has two slots), got " +
                     std::to_string(p.tuning.size()));
  VariantSlots s;
  s.variants = {0};
  if (p.tuning.size() == 2) {
    const bool second_lower = p.tuning[1].x_egr_lo < p.tuning[0].x_egr_lo;
    s.variants = second_lower ? std::vector<int>{1, 0} : std::vector<int>{0, 1};
    s.x_egr_split = p.tuning[static_cast<std::size_t>(s.variants[1])].x_egr_lo;
  }
  return s;
}

OnlineGrid build_online_grid(const grids::Grid& grid, const expl::FormulationOptions& options) {
  OnlineGrid g;
  expl::ControllerTable& t = g.skeleton;
  t.speed_rpm = grid.n_e_rpm;
  t.fuel_mg = grid.fuel_mg;
  t.dt_s = grid.dt_s;
  if (grid.points.empty()) throw InputError("grid: key 'points': expected at least one point");
  t.u_min = grid.points.front().u_min;
  t.u_max = grid.points.front().u_max;
  for (const grids::GridPoint& p : grid.points) {
    t.u_min = t.u_min.cwiseMax(p.u_min);  // the tightest limits of the grid: one pair in a blob
    t.u_max = t.u_max.cwiseMin(p.u_max);
  }
  for (std::size_t n = 0; n < grid.points.size(); ++n) {
    const grids::GridPoint& p = grid.points[n];
    const VariantSlots slots = variant_slots(p);
    expl::GridNodeTables node;
    node.feasible = p.feasible;
    node.x_ss = p.x_ss;
    node.u_ss = p.u_ss;
    node.A = p.A;
    node.B = p.B;
    node.Bf = p.B_f;
    node.x_egr_split = slots.x_egr_split;
    std::vector<expl::PointModel> models;
    for (int v : slots.variants) {
      const expl::PointModel m = expl::point_model(grid, static_cast<int>(n), v, options);
      expl::ExplicitController fb, ff;
      const expl::ThetaBox bfb = expl::fb_theta_box(m), bff = expl::ff_theta_box(m);
      fb.theta_lb = bfb.lb;
      fb.theta_ub = bfb.ub;
      ff.theta_lb = bff.lb;
      ff.theta_ub = bff.ub;
      node.fb.push_back(fb);
      node.ff.push_back(ff);
      models.push_back(m);
    }
    t.nodes.push_back(node);
    g.models.push_back(models);
    g.grid_variant.push_back(slots.variants);
  }
  return g;
}

}  // namespace empc::sim
