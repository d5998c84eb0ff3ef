#include "tools/sim/measurement_filter.hpp"

#include <cmath>

namespace empc::sim {

namespace {
double gain(double tau_s, double dt_s) {
  return tau_s > 0 ? 1 - std::exp(-dt_s / tau_s) : 1.0;
}
}  // namespace

MeasurementFilter::MeasurementFilter(const grids::MeasurementFilterSettings& s, double dt_s)
    : gain_(gain(s.tau_p_im_s, dt_s), gain(s.tau_x_egr_s, dt_s)) {}

Eigen::Vector2d MeasurementFilter::step(const Eigen::Vector2d& y) {
  if (!started_) {
    y_f_ = y;
    started_ = true;
    return y_f_;
  }
  y_f_ += gain_.cwiseProduct(y - y_f_);
  return y_f_;
}

}  // namespace empc::sim
