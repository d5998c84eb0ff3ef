#pragma once
// The oscillation left after settling: how far each actuator command still swings once the
// operating point and the set-point have been still long enough for the loop to settle.
//
// A sample k is judged when rho = (n_e, fuel) and r have not moved for `still_s` before it and do
// not move within half a window after it. Its residual is u_k minus the centred moving average
// of u over `window_s` (which takes out the slow settling, so a drift is not an oscillation).
// The amplitude of a still stretch is half the peak-to-peak of its residuals; the figure is the
// largest over the stretches, in percent of the actuator's travel range (u_max - u_min). A sine
// u = c + a sin(2 pi f t) gives a to within a |sin(pi f T) / (pi f T)| (T the window: what of the
// sine the average keeps): 2 % at 2 or 3 Hz, at most 22 % above 1.4 Hz; slower swings fade
// into the average, so this is a detector of limit cycles (the engine's are at about 2 Hz), not
// of slow drift.
#include <Eigen/Dense>
#include <cmath>

#include "grids/grid.hpp"
#include "tools/sim/closed_loop.hpp"

namespace empc::sim {

struct OscillationOptions {
  double window_s = 1.0;  // centred moving average the residual is taken about
  double still_s = 3.0;   // rho and r still for this long before a sample is judged
};

struct Oscillation {
  // Largest amplitude per actuator, percent of its travel range; NaN when no sample was judged.
  double egr_pct = NAN, vgt_pct = NAN;
  double judged_s = 0;     // time judged (samples times dt)
  double max_pct() const;  // the larger of the two (NaN when none was judged)
};

// `u_range_pct`: the travel ranges (u_max - u_min) of EGR and VGT, percent of stroke.
Oscillation measure_oscillation(const Trace& trace, double dt_s, const Eigen::Vector2d& u_range_pct,
                                const OscillationOptions& options = {});

// The actuators' travel ranges u_max - u_min of the grid (its first feasible point; the
// actuator limits are the config's, the same at every point).
Eigen::Vector2d actuator_range(const grids::Grid& grid);

}  // namespace empc::sim
