#include "tools/sim/random_drive.hpp"

#include <algorithm>
#include <cmath>
#include <random>

#include "common/error.hpp"

namespace empc::sim {

namespace {

constexpr double kHoldMin_s = 2, kHoldMax_s = 6;       // time at a target
constexpr double kRampMin_s = 0.04, kRampMax_s = 1.5;  // time to get there
constexpr double kFuelCutShare = 0.1;                  // segments that cut the fuel

// Uniform in [0, 1) from 53 random bits: the same on every standard library.
double unit(std::mt19937_64& g) {
  return static_cast<double>(g() >> 11) * 0x1.0p-53;
}
double uniform(std::mt19937_64& g, double lo, double hi) {
  return lo + (hi - lo) * unit(g);
}
std::size_t pick(std::mt19937_64& g, std::size_t n) {
  return std::min(n - 1, static_cast<std::size_t>(unit(g) * static_cast<double>(n)));
}

double full_load_at(const grids::Grid& grid, double n_e) {
  const std::vector<double>& n = grid.n_e_rpm;
  const auto it = std::upper_bound(n.begin(), n.end(), n_e);
  const std::size_t i =
      std::clamp<std::size_t>(static_cast<std::size_t>(it - n.begin()), 1, n.size() - 1);
  const double w = std::clamp((n_e - n[i - 1]) / (n[i] - n[i - 1]), 0.0, 1.0);
  return (1 - w) * grid.full_load_fuel_mg[i - 1] + w * grid.full_load_fuel_mg[i];
}

struct Target {
  double n_e, fuel;
};

Target draw_target(const grids::Grid& grid, const std::vector<std::pair<int, int>>& feasible,
                   std::mt19937_64& g) {
  const auto [i, j] = feasible[pick(g, feasible.size())];
  // a feasible 4-neighbour (or the node itself) to move towards
  std::vector<std::pair<int, int>> next = {{i, j}};
  const int di[4] = {1, -1, 0, 0}, dj[4] = {0, 0, 1, -1};
  for (int k = 0; k < 4; ++k) {
    const int a = i + di[k], b = j + dj[k];
    if (a >= 0 && b >= 0 && a < grids::kSpeeds && b < grids::kFuels && grid.at(a, b).feasible)
      next.emplace_back(a, b);
  }
  const auto [a, b] = next[pick(g, next.size())];
  const double w = unit(g);
  Target t;
  t.n_e = (1 - w) * grid.at(i, j).n_e_rpm + w * grid.at(a, b).n_e_rpm;
  t.fuel = (1 - w) * grid.at(i, j).fuel_mg + w * grid.at(a, b).fuel_mg;
  t.fuel = std::min(t.fuel, full_load_at(grid, t.n_e));
  if (unit(g) < kFuelCutShare) t.fuel = 0;
  return t;
}

}  // namespace

Scenario random_drive(const grids::Grid& grid, unsigned long seed, double seconds, double dt) {
  std::vector<std::pair<int, int>> feasible;
  for (int i = 0; i < grids::kSpeeds; ++i)
    for (int j = 0; j < grids::kFuels; ++j)
      if (grid.at(i, j).feasible) feasible.emplace_back(i, j);
  if (feasible.empty()) throw InputError("random scenario: the grid has no feasible point");
  if (!(seconds > 0 && dt > 0)) throw InputError("random scenario: duration and dt must be > 0");

  std::mt19937_64 g(seed);
  Scenario s;
  s.name = "random";
  s.dt_s = dt;
  s.plot_seconds = std::min(seconds, 60.0);
  const auto n = static_cast<std::size_t>(std::llround(seconds / dt));
  // start at a target, then ramp/hold segment by segment
  Target from = draw_target(grid, feasible, g);
  from.fuel = std::max(from.fuel, grid.fuel_mg.front());  // no start in a fuel cut
  double t0 = 0;
  Target to = from;
  double ramp = 0, hold = uniform(g, kHoldMin_s, kHoldMax_s);
  for (std::size_t k = 0; k < n; ++k) {
    const double t = dt * static_cast<double>(k);
    if (t >= t0 + ramp + hold) {
      from = to;
      to = draw_target(grid, feasible, g);
      t0 = t;
      ramp = uniform(g, kRampMin_s, kRampMax_s);
      hold = uniform(g, kHoldMin_s, kHoldMax_s);
    }
    const double w = ramp > 0 ? std::clamp((t - t0) / ramp, 0.0, 1.0) : 1.0;
    s.n_e_rpm.push_back((1 - w) * from.n_e + w * to.n_e);
    s.fuel_mg.push_back((1 - w) * from.fuel + w * to.fuel);
  }
  return s;
}

}  // namespace empc::sim
