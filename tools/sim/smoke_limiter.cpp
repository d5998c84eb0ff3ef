#include "tools/sim/smoke_limiter.hpp"

#include <algorithm>

namespace empc::sim {

namespace {
// lambda_O at or above this reads as a fuel cut (the engine model reports a cut as its
// lambda_max of 100; no fuelled sample of the grid comes near 20).
constexpr double kFuelCutLambda = 20;
}  // namespace

double SmokeLimiter::fuel(double demand_mg, double last_mg, const grids::PlantOutputs& y,
                          double n_e_rpm) {
  if (!on()) return demand_mg;
  const double charge = y.p_im_Pa * n_e_rpm;
  double q = NAN;
  if (last_mg > 0 && std::isfinite(y.lambda_O) && y.lambda_O < kFuelCutLambda) {
    q = y.lambda_O * last_mg;
    // the slope only between consecutive fuelled samples (q_ before a cut is another charge's)
    const double falling = trend_ ? std::max(0.0, q_ - q) : 0.0;
    q_ = q;
    charge_ = charge;
    trend_ = true;
    q -= falling;
  } else if (std::isfinite(q_) && charge_ > 0) {
    q = q_ * charge / charge_;
    trend_ = false;
  }
  if (!std::isfinite(q)) return demand_mg;
  return std::clamp(q / lambda_min_, 0.0, demand_mg);
}

}  // namespace empc::sim
