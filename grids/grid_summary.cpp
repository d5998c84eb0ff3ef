#include "grids/grid_summary.hpp"

#include <algorithm>
#include <cmath>

namespace empc::grids {

namespace {

FitQuantiles quantiles(std::vector<double> v) {
  FitQuantiles q;
  std::vector<double> ok;
  for (double x : v) {
    if (std::isfinite(x))
      ok.push_back(x);
    else
      ++q.undefined;
  }
  if (ok.empty()) return q;
  std::sort(ok.begin(), ok.end());
  const auto at = [&](double f) {
    return ok[static_cast<std::size_t>(std::floor(f * static_cast<double>(ok.size() - 1)))];
  };
  q.min = ok.front();
  q.p10 = at(0.1);
  q.median = at(0.5);
  q.max = ok.back();
  return q;
}

// NaN (undefined) sorts as the worst.
double worst_of(const GridPoint& p) {
  const double a = std::isfinite(p.fit_free_p_im) ? p.fit_free_p_im : -1e9;
  const double b = std::isfinite(p.fit_free_x_egr) ? p.fit_free_x_egr : -1e9;
  return std::min(a, b);
}

}  // namespace

FitSummary summarize_fits(const Grid& grid, double goal_percent) {
  FitSummary s;
  s.goal_percent = goal_percent;
  std::vector<double> fp, fx, op, ox;
  std::vector<int> idx;
  for (std::size_t k = 0; k < grid.points.size(); ++k) {
    const GridPoint& p = grid.points[k];
    if (!p.feasible) continue;
    ++s.feasible;
    fp.push_back(p.fit_free_p_im);
    fx.push_back(p.fit_free_x_egr);
    op.push_back(p.fit_onestep_p_im);
    ox.push_back(p.fit_onestep_x_egr);
    if (worst_of(p) >= goal_percent) ++s.meeting_goal;
    if (!(p.spectral_radius < 1)) ++s.unstable;
    idx.push_back(static_cast<int>(k));
  }
  s.fraction_meeting_goal = s.feasible ? static_cast<double>(s.meeting_goal) / s.feasible : 0.0;
  s.free_p_im = quantiles(fp);
  s.free_x_egr = quantiles(fx);
  s.onestep_p_im = quantiles(op);
  s.onestep_x_egr = quantiles(ox);
  std::stable_sort(idx.begin(), idx.end(), [&](int a, int b) {
    return worst_of(grid.points[static_cast<std::size_t>(a)]) <
           worst_of(grid.points[static_cast<std::size_t>(b)]);
  });
  if (idx.size() > 8) idx.resize(8);
  s.worst = idx;
  return s;
}

}  // namespace empc::grids
