#include "tools/sim/egr_smoke_guard.hpp"

#include <algorithm>
#include <cmath>

namespace empc::sim {

double expected_lambda(double lambda_O, double last_mg, double fuel_mg) {
  if (!(last_mg > 0) || !(fuel_mg > 0) || !std::isfinite(lambda_O)) return lambda_O;
  return lambda_O * last_mg / fuel_mg;
}

EgrSmokeGuard::EgrSmokeGuard(const grids::EgrSmokeGuardSettings& settings, double dt_s)
    : s_(settings), rise_per_sample_(settings.recover_per_s * dt_s) {}

double EgrSmokeGuard::step(double lambda) {
  if (!s_.enabled) return scale_ = 1;
  // NaN (no estimate) asks for no cut
  const double target =
      std::isnan(lambda)
          ? 1.0
          : std::clamp((lambda - s_.lambda_zero) / (s_.lambda_full - s_.lambda_zero), 0.0, 1.0);
  // falls at once (the smoke comes within a fraction of a second of a tip-in), rises slowly
  scale_ = std::min(target, scale_ + rise_per_sample_);
  return scale_;
}

}  // namespace empc::sim
