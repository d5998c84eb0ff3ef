#pragma once
// Weight tuning with the engine in the loop (paper, Sec. III-A: "tuned by closed-loop
// simulation"): the FB MPC's (Q_e, R) and the FF MPC's (Q_ff, R_ff) of every tuning region the
// training set visits, searched by NLopt's Subplex on the closed loop of the online controllers
// with the engine model, over a training set that is not the test cycle (tools/sim/training.hpp).
//
// Only ratios of weights shape an MPC, so a weight set moves in three coordinates: log10
// multipliers of the x_egr tracking weight (against the p_im one, which stays) and of the EGR and
// VGT rate weights, applied as D W D with diagonal D so that off-diagonal terms scale along and
// W stays symmetric positive definite.
//   phase fb: scheme FB only, moves (Q_e, R);  phase ff: scheme FF MPC + FB, moves (Q_ff, R_ff)
//     with the FB weights of phase fb.
//   stage 1 (shared): one move applied to every region, from the config's weights;
//   stage 2 (per region): each region the training set visits in turn, a move of its own on top.
// The training set runs on the nominal engine and on `engine_variants` more: each of A_vgtmax,
// A_egrmax and eta_tmmax scaled by a factor drawn (seeded) from [1 - spread, 1 + spread]. The
// two-state LPV model is identified on the nominal engine only, so weights tuned on it alone sit
// at the edge of the loop's stability margin: on a turbine 10 % stronger the VGT relays at 2 Hz.
// Drawn variants, not the study's --robustness corners, so the figures on those stay a test.
// A move is kept only if it lowers the training set's cost (tools/sim/tuning_cost.hpp: the mean
// of the scenarios' J) by at least 0.5 %, so the result is never worse on the training set than
// its start, and no weight moves for a gain within the training set's noise.
#include <array>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "explicit/formulate/point_from_grid.hpp"
#include "grids/grid.hpp"
#include "tools/engine/engine_parameters.hpp"
#include "tools/sim/engine_overrides.hpp"
#include "tools/sim/loop_controller.hpp"
#include "tools/sim/metrics.hpp"
#include "tools/sim/tuning_cost.hpp"

namespace empc::sim {

enum class TuningPhase { Fb, Ff };
const char* phase_name(TuningPhase p);
// "fb", "ff", "fb,ff"; InputError naming `where` otherwise.
std::vector<TuningPhase> parse_phases(const std::string& list, const std::string& where);

struct TuningOptions {
  std::vector<std::string> training;  // empty: default_training_names()
  unsigned long seed = 1;             // of the random scenario and the engine variants
  int engine_variants = 4;            // drawn engines besides the nominal one (0: nominal only)
  double variant_spread = 0.1;        // each factor within 1 +- this
  std::vector<TuningPhase> phases = {TuningPhase::Fb, TuningPhase::Ff};
  Impl impl = Impl::Online;  // Online (with `formulation`) or OnlineUnblocked
  expl::FormulationOptions formulation;
  int shared_evals = 40;   // closed-loop training-set runs of stage 1, per phase
  int region_evals = 12;   // of stage 2, per visited region and phase (0: no stage 2)
  double log10_range = 3;  // each multiplier within 10^(+-range) of its start
  unsigned threads = 0;    // 0: default_threads()
  bool quiet = false;
};

using WeightMove = std::array<double, 3>;  // log10 multipliers: x_egr tracking, EGR rate, VGT rate

struct TuningStep {
  TuningPhase phase = TuningPhase::Fb;
  int region = -1;  // -1: the shared stage
  std::string name;
  WeightMove move{};
  double cost_before = 0, cost_after = 0;
  int evals = 0;
  bool kept = false;
};

struct ScenarioFigures {
  std::string scenario, scheme;
  RunMetrics m;
  CostTerms cost;
};

struct TuningResult {
  std::vector<TuningStep> steps;
  std::vector<std::vector<ParameterScale>> variants;  // the engine variants' factors
  std::vector<ScenarioFigures> before, after;         // every phase's scheme on every scenario
  std::vector<grids::TuningWeights> weights_before, weights_after;  // per region
  std::vector<bool> visited;                                        // per region
  std::string impl;
  int runs = 0;  // closed-loop training-set runs in all
  double seconds = 0;
  grids::Grid tuned;
  nlohmann::json to_json() const;
  std::string markdown() const;
};

TuningResult tune_weights(const grids::Grid& grid, const engine::EngineParameters& engine,
                          const TuningOptions& options);

// The training engines' factors: `count` draws, seeded, of A_vgtmax, A_egrmax and eta_tmmax
// within 1 +- spread.
std::vector<std::vector<ParameterScale>> draw_engine_variants(int count, double spread,
                                                              unsigned long seed);

// D W D with D = diag(sqrt(10^a), sqrt(10^b)).
Eigen::Matrix2d scale_weight(const Eigen::Matrix2d& w, double log10_a, double log10_b);
// The phase's weights of `w` moved by `x`.
grids::TuningWeights moved(const grids::TuningWeights& w, TuningPhase phase, const WeightMove& x);

// Writes `config_in` (a grid config file) with the tuned Q_e, R, Q_ff and R_ff of every region
// to `out` (atomically). InputError naming the file and key if its regions are not the grid's.
void write_tuned_config(const std::filesystem::path& config_in, const TuningResult& result,
                        const std::filesystem::path& out);

}  // namespace empc::sim
