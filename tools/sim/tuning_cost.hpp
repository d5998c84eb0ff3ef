#pragma once
// The cost one closed-loop run contributes to the weight tuning. Each term is divided by a scale a
// calibration engineer would call "one unit of bad", so that the terms are comparable and the
// same on every scenario and engine, not relative to some starting run:
//   J = e_p_im / 0.05 bar + e_x_egr / 0.01 + travel / (10 %/s) + smoke share / 1 %
//       + oscillation / 0.5 %
// where travel is the EGR plus VGT travel per second, the smoke share is the fraction of the
// run's time below the smoke limit, and oscillation is the larger actuator's oscillation left
// after settling (tools/sim/oscillation.hpp, percent of travel; 0 where the run never held still
// long enough), whose unit is the limit-cycle check's threshold: travel per second alone cannot
// tell a limit cycle at one node from the moves of a drive, and a run that relays at a stop for
// a few seconds costs less travel than one that tracks. A run that fails (a QP that did not solve,
// a non-finite signal, weights the formulation rejects) costs kFailedRunCost, far above any real
// run.
#include <nlohmann/json.hpp>

#include "tools/sim/metrics.hpp"

namespace empc::sim {

inline constexpr double kCostScaleP_bar = 0.05;  // mean |p_im - r|
inline constexpr double kCostScaleX = 0.01;      // mean |x_egr - r|
inline constexpr double kCostScaleTravel = 10;   // (EGR + VGT) travel, percent per second
inline constexpr double kCostScaleSmoke = 0.01;  // share of the time below lambda_min
inline constexpr double kCostScaleOsc = 0.5;     // oscillation after settling, % of travel
inline constexpr double kFailedRunCost = 1e4;

struct CostTerms {
  double p = 0, x = 0, travel = 0, smoke = 0, osc = 0;
  bool failed = false;
  double total() const { return failed ? kFailedRunCost : p + x + travel + smoke + osc; }
};

CostTerms cost_terms(const RunMetrics& m);
nlohmann::json cost_json(const CostTerms& c);

}  // namespace empc::sim
