#pragma once
// The x_egr set-point's smoke guard (grids::EgrSmokeGuardSettings): set-point management in
// front of the FB MPC, as an ECU lowers its EGR demand when the air charge is short. It only
// changes the r_x_egr the controller is given; the controllers, their blob and the map stay.
#include "grids/grid_config.hpp"

namespace empc::sim {

// The lambda_O the ECU expects at the fuel it is about to inject: the last sample's lambda_O
// scaled by the fuel ratio (lambda_O is inversely proportional to the fuel at a given oxygen
// flow). After a fuel cut there is nothing to scale: the measured lambda_O is returned.
double expected_lambda(double lambda_O, double last_mg, double fuel_mg);

class EgrSmokeGuard {
 public:
  EgrSmokeGuard(const grids::EgrSmokeGuardSettings& settings, double dt_s);
  // The scale of this sample's r_x_egr (in [0, 1]) at the expected lambda_O; always 1 when the
  // guard is disabled.
  double step(double lambda_expected);
  double scale() const { return scale_; }

 private:
  grids::EgrSmokeGuardSettings s_;
  double rise_per_sample_;
  double scale_ = 1;
};

}  // namespace empc::sim
