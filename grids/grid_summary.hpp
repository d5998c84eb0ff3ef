#pragma once
// The identification report of a grid: how many feasible points reach the fit goal (free-run fit
// >= 80 % for both outputs; the goal is 90 % of the feasible points), the distribution of the
// fits and the worst points. Undefined fits (an output that did not move) count as missing the
// goal, so nothing looks better than it is.
#include <vector>

#include "grids/grid.hpp"

namespace empc::grids {

struct FitQuantiles {
  double min = 0, p10 = 0, median = 0, max = 0;
  int undefined = 0;  // NaN fits among the feasible points
};

struct FitSummary {
  int feasible = 0;
  int meeting_goal = 0;  // both free-run fits >= goal_percent
  double goal_percent = 80;
  double fraction_meeting_goal = 0;  // of the feasible points
  FitQuantiles free_p_im, free_x_egr, onestep_p_im, onestep_x_egr;
  std::vector<int> worst;  // feasible point indices, lowest min(free p_im, free x_egr) first (<=8)
  int unstable = 0;        // feasible points with spectral radius >= 1
};

FitSummary summarize_fits(const Grid& grid, double goal_percent = 80);

}  // namespace empc::grids
