#include "grids/calibration_summary.hpp"

#include <cmath>

#include "grids/tolerances.hpp"

namespace empc::grids {

namespace {

void widen(NeighbourJump& j, double size, int from, int to) {
  if (size > j.size || j.from < 0) j = {size, from, to};
}

}  // namespace

Eigen::Vector2d point_margin(const GridPoint& p) {
  return (p.u_ss - p.u_min).cwiseMin(p.u_max - p.u_ss);
}

bool below_margin(const Grid& grid, const GridPoint& p) {
  return (point_margin(p).array() < grid.margin_pct.array() - tol::kMarginMet).any();
}

CalibrationSummary summarize_calibration(const Grid& grid) {
  CalibrationSummary s;
  s.margin_pct = grid.margin_pct;
  s.min_margin = Eigen::Vector2d::Constant(INFINITY);
  for (int i = 0; i < kSpeeds; ++i)
    for (int j = 0; j < kFuels; ++j) {
      const GridPoint& p = grid.at(i, j);
      if (!p.feasible) continue;
      s.min_margin = s.min_margin.cwiseMin(point_margin(p));
      if (below_margin(grid, p)) ++s.below_margin;
      const int k = i * kFuels + j;
      // The neighbour at the next speed and at the next fuel: every adjacent pair once.
      for (const auto& [di, dj] : {std::pair{1, 0}, std::pair{0, 1}}) {
        if (i + di >= kSpeeds || j + dj >= kFuels) continue;
        const GridPoint& q = grid.at(i + di, j + dj);
        if (!q.feasible) continue;
        const int l = (i + di) * kFuels + j + dj;
        for (int c = 0; c < 2; ++c) {
          widen(s.u_ss[c], std::abs(p.u_ss(c) - q.u_ss(c)), k, l);
          widen(s.r[c], std::abs(p.r(c) - q.r(c)), k, l);
        }
      }
    }
  if (!std::isfinite(s.min_margin(0))) s.min_margin.setZero();
  return s;
}

}  // namespace empc::grids
