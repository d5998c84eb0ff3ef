#pragma once
// From the grid file to the formulations: one PointModel per grid point and tuning variant.
// The grid gives the LPV model, steady state, limits and tuning weights; what it does not give
// (horizon design, slack weights, how wide Theta is) comes from FormulationOptions.
#include <Eigen/Dense>

#include "explicit/formulate/point_model.hpp"
#include "grids/grid.hpp"

namespace empc::expl {

struct FormulationOptions {
  // The shipped design, for the compiler and the online controllers alike: N = 50, one move block
  // (du_0, then held), the state limits at steps 1 and 10. Measured on the whole grid
  // (docs/compile.md): two or more blocks give 5-40 times the regions and trees beyond an ECU's
  // flash.
  MpcDesign design;
  double mu_fb = 1e4, mu_ff = 1e4;
  // Theta (docs/theta_box.md): the grid-wide envelope of the steady states and set-points,
  // widened on each side by this fraction of its span (transients overshoot the steady states).
  double envelope_margin = 0.25;
  // Largest one-sample change of x; zero entries are replaced by the point's model-derived bound
  // dx_max_from_model (conservative).
  Eigen::Vector2d dx_max = Eigen::Vector2d::Zero();
  double ubar_margin = 0.0;  // percent

  FormulationOptions() {
    design.blocking.lengths = {1};
    design.constrained_steps = {1, 10};
  }
};

// The grid-wide ranges of x and r (feasible points' steady states and set-points, widened by the
// margin; x_egr kept within [0, 1]); dx_max and ubar_margin are filled per point.
PhysicalRanges grid_ranges(const grids::Grid& grid, const FormulationOptions& options);

// The model of grid point `index` (row-major) for its tuning variant `variant` (0 = the region
// containing the set-point). InputError naming the point for an out-of-range variant or a point
// without tuning variants. The result is not yet validated: the builders do that.
PointModel point_model(const grids::Grid& grid, int index, int variant,
                       const FormulationOptions& options);

}  // namespace empc::expl
