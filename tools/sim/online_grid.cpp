#include "tools/sim/online_grid.hpp"

#include <string>

#include "common/error.hpp"
#include "explicit/compile_grid.hpp"
#include "explicit/formulate/theta_box.hpp"

namespace empc::sim {

OnlineGrid build_online_grid(const grids::Grid& grid, const expl::FormulationOptions& options) {
  OnlineGrid g;
  expl::ControllerTable& t = g.skeleton;
  t.speed_rpm = grid.n_e_rpm;
  t.fuel_mg = grid.fuel_mg;
  t.dt_s = grid.dt_s;
  if (grid.points.empty()) throw InputError("grid: key 'points': expected at least one point");
  t.u_min = grid.points.front().u_min;
  t.u_max = grid.points.front().u_max;
  for (const grids::GridPoint& p : grid.points)
    if ((p.u_min - t.u_min).norm() > 0 || (p.u_max - t.u_max).norm() > 0)
      throw InputError("grid point (" + std::to_string(p.i) + ", " + std::to_string(p.j) +
                       "): key 'u_min'/'u_max': expected the same actuator limits at every point "
                       "(the runtime clamps with one pair)");
  for (std::size_t n = 0; n < grid.points.size(); ++n) {
    const grids::GridPoint& p = grid.points[n];
    const expl::VariantOrder slots = expl::variant_order(p);
    if (slots.variants.empty())
      throw InputError("grid point (" + std::to_string(p.i) + ", " + std::to_string(p.j) +
                       "): key 'tuning': expected at least one tuning variant");
    expl::GridNodeTables node = expl::node_tables(p);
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
