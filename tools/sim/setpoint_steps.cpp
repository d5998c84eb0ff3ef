#include "tools/sim/setpoint_steps.hpp"

#include <cmath>

#include "common/error.hpp"
#include "tools/sim/limit_cycles.hpp"

namespace empc::sim {

namespace {

constexpr double kArrive_s = 1, kHold_s = 2, kStep_s = 4;
const Eigen::Vector2d kSteps[] = {{0.05, 0}, {-0.05, 0}, {0, 0.02}, {0, -0.02}};

// The feasible node nearest (in index steps) to the fractions (a, b) of the index ranges.
const grids::GridPoint& node_near(const grids::Grid& grid, double a, double b) {
  const double i0 = a * (grids::kSpeeds - 1), j0 = b * (grids::kFuels - 1);
  const grids::GridPoint* best = nullptr;
  double best_d = INFINITY;
  for (int i = 0; i < grids::kSpeeds; ++i)
    for (int j = 0; j < grids::kFuels; ++j) {
      const double d = std::hypot(i - i0, j - j0);
      if (grid.at(i, j).feasible && d < best_d) best = &grid.at(i, j), best_d = d;
    }
  if (!best) throw InputError("setpoints scenario: the grid has no feasible point");
  return *best;
}

void append(Scenario& s, double n, double w, const Eigen::Vector2d& offset, double seconds) {
  const auto k = static_cast<std::size_t>(std::llround(seconds / s.dt_s));
  s.n_e_rpm.insert(s.n_e_rpm.end(), k, n);
  s.fuel_mg.insert(s.fuel_mg.end(), k, w);
  s.r_offset.insert(s.r_offset.end(), k, offset);
}

}  // namespace

Scenario setpoint_steps(const grids::Grid& grid, double dt) {
  Scenario s;
  s.name = "setpoints";
  s.dt_s = dt;
  const double at[4][2] = {{0.25, 0.25}, {0.75, 0.25}, {0.75, 0.75}, {0.25, 0.75}};
  for (int c = 0; c < 4; ++c) {
    const grids::GridPoint& p = node_near(grid, at[c][0], at[c][1]);
    if (c > 0) {  // ramp from the previous node
      const double n0 = s.n_e_rpm.back(), w0 = s.fuel_mg.back();
      const auto k = static_cast<std::size_t>(std::llround(kArrive_s / dt));
      for (std::size_t q = 1; q <= k; ++q) {
        const double f = static_cast<double>(q) / static_cast<double>(k);
        append(s, n0 + f * (p.n_e_rpm - n0), w0 + f * (p.fuel_mg - w0), Eigen::Vector2d::Zero(),
               dt);
      }
    }
    append(s, p.n_e_rpm, p.fuel_mg, Eigen::Vector2d::Zero(), kHold_s);
    for (const Eigen::Vector2d& step : kSteps)
      append(s, p.n_e_rpm, p.fuel_mg, reachable_step(p, step).offset, kStep_s);
  }
  s.plot_seconds = s.duration_s();
  return s;
}

}  // namespace empc::sim
