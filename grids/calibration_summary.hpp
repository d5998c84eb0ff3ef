#pragma once
// What a calibration engineer checks before signing a grid: how far each steady actuator position
// keeps from its stops (the feedback's authority both ways) and how smooth the set-point and
// feedforward maps are (the largest step between neighbouring feasible points). `grid show`
// prints it; docs/grid.md, "Actuator margins".
#include <Eigen/Dense>

#include "grids/grid.hpp"

namespace empc::grids {

// Distance of u_ss from the nearer of its two stops per actuator (%).
Eigen::Vector2d point_margin(const GridPoint& p);

// The largest absolute difference of one channel between two neighbouring feasible points (same
// speed and adjacent fuel, or same fuel and adjacent speed), and where it is.
struct NeighbourJump {
  double size = 0;
  int from = -1, to = -1;  // point indices (-1 when fewer than two feasible neighbours exist)
};

struct CalibrationSummary {
  Eigen::Vector2d margin_pct{0, 0};  // wanted (Grid::margin_pct)
  Eigen::Vector2d min_margin{0, 0};  // smallest over the feasible points, per actuator
  int below_margin = 0;              // feasible points nearer a stop than wanted
  NeighbourJump u_ss[2], r[2];       // per channel: (u_egr, u_vgt) and (p_im, x_egr)
};

CalibrationSummary summarize_calibration(const Grid& grid);

// True when the point keeps less than the grid's margin from a stop (the tolerance absorbs the
// optimiser's last digits on a bound).
bool below_margin(const Grid& grid, const GridPoint& p);

}  // namespace empc::grids
