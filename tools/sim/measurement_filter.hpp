#pragma once
// The ECU's measurement filter in the closed loop (grids::MeasurementFilterSettings): a
// first-order low-pass on the measured p_im and x_egr before the controller. Without it the
// FB MPC passes sensor noise straight to the actuators (its gain on x is high against its rate
// weight R); with it the controller sees a lagged measurement, which the loop must tolerate
// without a limit cycle (empc limit-cycles runs with the config's filter).
//   y_f[k] = y_f[k-1] + a (y[k] - y_f[k-1]),  a = 1 - exp(-dt / tau)
// (the exact discretisation of 1 / (tau s + 1) for a measurement held over the sample), started
// at the first measurement so that a run starts without a transient; tau = 0 passes y through.
#include <Eigen/Dense>

#include "grids/grid_config.hpp"

namespace empc::sim {

class MeasurementFilter {
 public:
  MeasurementFilter(const grids::MeasurementFilterSettings& settings, double dt_s);
  // The filtered measurement (p_im [bar], x_egr) after this sample's `y`.
  Eigen::Vector2d step(const Eigen::Vector2d& y);
  bool active() const { return (gain_.array() < 1).any(); }

 private:
  Eigen::Vector2d gain_;  // a per channel (1: no filtering)
  Eigen::Vector2d y_f_ = Eigen::Vector2d::Zero();
  bool started_ = false;
};

}  // namespace empc::sim
