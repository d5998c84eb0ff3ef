#pragma once
// Tuning of the FB MPC weights (Q_e, R) per tuning region (paper, Sec. III-A) by a derivative-
// free search (NLopt, Subplex) on a closed-loop scenario with the online controllers. Each region
// is searched on its own, over log10 multipliers of the diagonals of Q_e and R (off-diagonal
// entries scaled along), the others held at their current values; a region the scenario never
// visits (no corner of weight > 0 in it) is left as it is. The cost of a run is
//   J = e_p_im / e_p_im,0 + e_x_egr / e_x_egr,0 + travel_weight (travel / travel_0)
// relative to the hand-set defaults' run (J = 1 + travel_weight there), so the search trades
// tracking against actuator wear in the same units everywhere.
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "grids/grid.hpp"
#include "tools/engine/engine_parameters.hpp"
#include "tools/sim/loop_controller.hpp"

namespace empc::sim {

struct TuningOptions {
  std::string scenario = "steps";
  Scheme scheme = Scheme::Fb;
  int max_evals = 40;          // closed-loop runs per region
  double log10_range = 1.5;    // multipliers within 10^(+-range)
  double travel_weight = 0.1;  // weight of actuator travel in J
  bool quiet = false;
};

struct RegionTuning {
  int region = -1;
  std::string name;
  bool visited = false;
  grids::TuningWeights before, after;
  double cost_before = 0, cost_after = 0;  // J with all regions as before / after this one
  int evals = 0;
};

struct TuningResult {
  std::vector<RegionTuning> regions;
  double cost_default = 0, cost_tuned = 0;  // J of the defaults and of all tuned regions together
  double e_p_im_default = 0, e_x_egr_default = 0, e_p_im_tuned = 0, e_x_egr_tuned = 0;
  grids::Grid tuned;  // the grid with the tuned weights
  nlohmann::json to_json() const;
  std::string markdown() const;
};

TuningResult tune_regions(const grids::Grid& grid, const engine::EngineParameters& engine,
                          const TuningOptions& options);

// Writes `config_in` (a grid config file) with the tuned Q_e and R of every region to `out`.
void write_tuned_config(const std::filesystem::path& config_in, const TuningResult& result,
                        const std::filesystem::path& out);

}  // namespace empc::sim
