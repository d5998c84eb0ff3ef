#pragma once
// The cost one closed-loop run contributes to the weight tuning. Each term is divided by a scale a
// calibration engineer would call "one unit of bad", so that the terms are comparable and the
// same on every scenario and engine, not relative to some starting run:
//   J = e_p_im / 0.05 bar + e_x_egr / 0.01 + travel / (10 %/s) + smoke share / 1 %
// where travel is the EGR plus VGT travel per second and the smoke share is the fraction of the
// run's time below the smoke limit. A run that fails (a QP that did not solve, a non-finite
// signal, weights the formulation rejects) costs kFailedRunCost, far above any real run.
#include <nlohmann/json.hpp>

#include "tools/sim/metrics.hpp"

namespace empc::sim {

inline constexpr double kCostScaleP_bar = 0.05;  // mean |p_im - r|
inline constexpr double kCostScaleX = 0.01;      // mean |x_egr - r|
inline constexpr double kCostScaleTravel = 10;   // (EGR + VGT) travel, percent per second
inline constexpr double kCostScaleSmoke = 0.01;  // share of the time below lambda_min
inline constexpr double kFailedRunCost = 1e4;

struct CostTerms {
  double p = 0, x = 0, travel = 0, smoke = 0;
  bool failed = false;
  double total() const { return failed ? kFailedRunCost : p + x + travel + smoke; }
};

CostTerms cost_terms(const RunMetrics& m);
nlohmann::json cost_json(const CostTerms& c);

}  // namespace empc::sim
