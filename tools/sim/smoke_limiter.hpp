#pragma once
// The ECU's smoke limiter in the closed loop (grids::SmokeLimiterSettings): the injected fuel is
// at most what keeps lambda_O at lambda_min given the estimated oxygen in the cylinders' charge.
//
// The estimate, in fuel units: q = lambda_O * fuel, the most fuel the charge burns at lambda 1
// (lambda_O is the charge's oxygen over the fuel's need, so q does not depend on the fuel).
//   fuelled: q from the last sample's lambda_O and fuel; when q is falling (on a tip-in the
//     richer exhaust comes back as EGR and the charge's oxygen drops for a second), it is taken
//     one more step down the same slope, so that lambda_O ends the coming sample at lambda_min
//     rather than below it;
//   in a fuel cut lambda_O says nothing (no fuel): q is the last fuelled one scaled by the
//     speed-density charge p_im n_e against then (the ECU's estimate of the air charge from the
//     manifold pressure; the charge is fresh air after a cut, so this errs on the safe side).
// Before any fuelled sample there is no estimate and the demand passes.
#include <cmath>

#include "grids/plant.hpp"

namespace empc::sim {

class SmokeLimiter {
 public:
  // lambda_min <= 0: off (the demand always passes).
  explicit SmokeLimiter(double lambda_min) : lambda_min_(lambda_min) {}
  // This sample's fuel for `demand_mg` at speed `n_e_rpm`, given the outputs `y` the last
  // sample's fuel `last_mg` produced.
  double fuel(double demand_mg, double last_mg, const grids::PlantOutputs& y, double n_e_rpm);
  bool on() const { return lambda_min_ > 0; }

 private:
  double lambda_min_;
  double q_ = NAN;       // the last estimate from a fuelled sample [mg]
  double charge_ = NAN;  // its speed-density charge p_im n_e [Pa rpm]
  bool trend_ = false;   // q_ is the sample just before (a slope to follow)
};

}  // namespace empc::sim
