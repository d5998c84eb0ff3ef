#include "tools/sim/full_load_holds.hpp"

#include <cmath>

#include "common/error.hpp"
#include "tools/sim/limit_cycles.hpp"

namespace empc::sim {

namespace {

// Each segment lasts the detector's 3 s of stillness plus 2.5 s judged and the half window after:
// a limit cycle of the engine's (0.5-2 Hz) shows at least one full period in it.
constexpr double kArrive_s = 1, kSegment_s = 6;
const Eigen::Vector2d kSteps[] = {{0.02, 0}, {-0.02, 0}, {0, 0.01}, {0, -0.01}};

void append(Scenario& s, double n, double w, const Eigen::Vector2d& offset, double seconds) {
  const auto k = static_cast<std::size_t>(std::llround(seconds / s.dt_s));
  s.n_e_rpm.insert(s.n_e_rpm.end(), k, n);
  s.fuel_mg.insert(s.fuel_mg.end(), k, w);
  s.r_offset.insert(s.r_offset.end(), k, offset);
}

// The 1 s ramp of speed and fuel from the scenario's last sample to (n, w), set-point unshifted.
void ramp_to(Scenario& s, double n, double w) {
  const double n0 = s.n_e_rpm.back(), w0 = s.fuel_mg.back();
  const auto k = static_cast<std::size_t>(std::llround(kArrive_s / s.dt_s));
  for (std::size_t q = 1; q <= k; ++q) {
    const double f = static_cast<double>(q) / static_cast<double>(k);
    append(s, n0 + f * (n - n0), w0 + f * (w - w0), Eigen::Vector2d::Zero(), s.dt_s);
  }
}

}  // namespace

Scenario full_load_holds(const grids::Grid& grid, double dt) {
  Scenario s;
  s.name = "fullload";
  s.dt_s = dt;
  for (int i = 0; i < grids::kSpeeds; ++i) {
    const grids::GridPoint* top = nullptr;
    for (int j = 0; j < grids::kFuels; ++j)
      if (grid.at(i, j).feasible) top = &grid.at(i, j);
    if (top == nullptr) continue;
    if (!s.n_e_rpm.empty()) ramp_to(s, top->n_e_rpm, top->fuel_mg);
    append(s, top->n_e_rpm, top->fuel_mg, Eigen::Vector2d::Zero(), kSegment_s);
    for (const Eigen::Vector2d& step : kSteps)
      append(s, top->n_e_rpm, top->fuel_mg, reachable_step(*top, step).offset, kSegment_s);
  }
  if (s.n_e_rpm.empty()) throw InputError("fullload scenario: the grid has no feasible point");
  s.plot_seconds = s.duration_s();
  return s;
}

}  // namespace empc::sim
