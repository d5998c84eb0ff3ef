#include "tools/sim/smoke_floor.hpp"

#include "grids/lpv.hpp"
#include "tools/engine/engine_plant.hpp"
#include "tools/sim/closed_loop.hpp"

namespace empc::sim {

namespace {

// The fixed rule as a controller: EGR at its lower stop, the VGT closed or at u_ss(rho).
class FixedRule : public LoopController {
 public:
  FixedRule(const grids::Grid& grid, bool vgt_closed) : grid_(grid), vgt_closed_(vgt_closed) {}
  void reset_to(const Eigen::Vector2d&) override {}
  ControlOutput step(const ControlInput& in, Scheme) override {
    const grids::LpvPoint at = grids::interpolate(grid_, in.speed_rpm, in.fuel_mg);
    ControlOutput out;
    out.u = Eigen::Vector2d(at.u_min[0], vgt_closed_ ? at.u_min[1] : at.u_ss[1]);
    out.u_ff = out.u;
    return out;
  }

 private:
  const grids::Grid& grid_;
  bool vgt_closed_;
};

}  // namespace

std::vector<SmokeFloorRow> smoke_floor(const grids::Grid& grid,
                                       const engine::EngineParameters& params,
                                       const Scenario& scenario, const EngineLimits& limits) {
  std::vector<SmokeFloorRow> rows;
  for (const bool closed : {false, true}) {
    FixedRule rule(grid, closed);
    engine::EnginePlant plant(params);
    const Trace t = run_closed_loop(grid, plant, rule, Scheme::Fb, scenario);
    rows.push_back({closed ? "EGR shut, VGT closed" : "EGR shut, VGT at u_ss(rho)",
                    run_metrics(t, limits, scenario.dt_s)});
  }
  return rows;
}

}  // namespace empc::sim
