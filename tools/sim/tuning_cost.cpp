#include "tools/sim/tuning_cost.hpp"

#include <cmath>

namespace empc::sim {

CostTerms cost_terms(const RunMetrics& m) {
  CostTerms c;
  const double s = m.seconds > 0 ? m.seconds : 1;
  c.p = m.e_p_im_bar / kCostScaleP_bar;
  c.x = m.e_x_egr / kCostScaleX;
  c.travel = (m.travel_egr_pct + m.travel_vgt_pct) / s / kCostScaleTravel;
  c.smoke = m.smoke_s / s / kCostScaleSmoke;
  // NaN: nothing judged (the run never held still long enough), which is no oscillation seen
  const double osc = std::fmax(m.osc_egr_pct, m.osc_vgt_pct);
  c.osc = std::isnan(osc) ? 0 : osc / kCostScaleOsc;
  c.failed = m.qp_failed > 0 || !std::isfinite(c.p + c.x + c.travel + c.smoke + c.osc);
  return c;
}

nlohmann::json cost_json(const CostTerms& c) {
  return {{"J", c.total()},   {"p_im", c.p},  {"x_egr", c.x},      {"travel", c.travel},
          {"smoke", c.smoke}, {"osc", c.osc}, {"failed", c.failed}};
}

}  // namespace empc::sim
