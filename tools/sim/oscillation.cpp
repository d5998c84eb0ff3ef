#include "tools/sim/oscillation.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

namespace empc::sim {

namespace {

// What counts as "not moved" between two samples: below any physical change of the operating
// point or the set-point, above the rounding of their interpolation.
constexpr double kStillRpm = 1e-6, kStillMg = 1e-6, kStillPa = 1e-3, kStillXegr = 1e-9;

bool moved(const TraceRow& a, const TraceRow& b) {
  return std::abs(a.n_e_rpm - b.n_e_rpm) > kStillRpm ||
         std::abs(a.u_delta_mg - b.u_delta_mg) > kStillMg ||
         std::abs(a.r_p_im_Pa - b.r_p_im_Pa) > kStillPa ||
         std::abs(a.r_x_egr - b.r_x_egr) > kStillXegr;
}

struct Swing {
  Eigen::Vector2d lo = Eigen::Vector2d::Constant(INFINITY), hi = -lo;
};

// The residuals' range over the judged samples [first, end) of the still stretch [a, b).
Swing stretch_swing(const Trace& t, std::size_t a, std::size_t first, std::size_t end,
                    std::size_t half) {
  // prefix sums of u over the stretch: the window [k - half, k + half] lies inside it
  std::vector<Eigen::Vector2d> sum(end + half - a + 1, Eigen::Vector2d::Zero());
  for (std::size_t k = a; k < end + half; ++k)
    sum[k - a + 1] = sum[k - a] + Eigen::Vector2d(t.rows[k].u_egr_pct, t.rows[k].u_vgt_pct);
  Swing s;
  const double n = static_cast<double>(2 * half + 1);
  for (std::size_t k = first; k < end; ++k) {
    const Eigen::Vector2d mean = (sum[k + half + 1 - a] - sum[k - half - a]) / n;
    const Eigen::Vector2d res = Eigen::Vector2d(t.rows[k].u_egr_pct, t.rows[k].u_vgt_pct) - mean;
    s.lo = s.lo.cwiseMin(res);
    s.hi = s.hi.cwiseMax(res);
  }
  return s;
}

}  // namespace

double Oscillation::max_pct() const {
  if (std::isnan(egr_pct) || std::isnan(vgt_pct)) return NAN;
  return std::max(egr_pct, vgt_pct);
}

Oscillation measure_oscillation(const Trace& t, double dt, const Eigen::Vector2d& range,
                                const OscillationOptions& o) {
  const auto half = static_cast<std::size_t>(std::max(1L, std::lround(0.5 * o.window_s / dt)));
  const auto still = std::max(half, static_cast<std::size_t>(std::lround(o.still_s / dt)));
  Oscillation out;
  Eigen::Vector2d amp = Eigen::Vector2d::Constant(-1);
  std::size_t judged = 0, a = 0;
  for (std::size_t b = 1; b <= t.rows.size(); ++b) {
    if (b < t.rows.size() && !moved(t.rows[b - 1], t.rows[b])) continue;
    // still stretch [a, b): judged from `still` samples in until half a window before its end
    const std::size_t first = a + still;
    if (b >= half + 1 && first + half < b) {
      const Swing s = stretch_swing(t, a, first, b - half, half);
      amp = amp.cwiseMax(0.5 * (s.hi - s.lo));
      judged += b - half - first;
    }
    a = b;
  }
  if (judged > 0) {
    out.egr_pct = 100 * amp[0] / range[0];
    out.vgt_pct = 100 * amp[1] / range[1];
  }
  out.judged_s = dt * static_cast<double>(judged);
  return out;
}

Eigen::Vector2d actuator_range(const grids::Grid& grid) {
  for (const grids::GridPoint& p : grid.points)
    if (p.feasible) return p.u_max - p.u_min;
  return grid.points.empty() ? Eigen::Vector2d(100, 100)
                             : Eigen::Vector2d(grid.points[0].u_max - grid.points[0].u_min);
}

}  // namespace empc::sim
