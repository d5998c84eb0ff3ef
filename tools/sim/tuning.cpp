#include "tools/sim/tuning.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <nlopt.hpp>
#include <random>
#include <set>

#include "common/error.hpp"
#include "common/parallel.hpp"
#include "common/progress.hpp"
#include "grids/bilinear.hpp"
#include "tools/engine/engine_plant.hpp"
#include "tools/sim/closed_loop.hpp"
#include "tools/sim/oscillation.hpp"
#include "tools/sim/study.hpp"
#include "tools/sim/training.hpp"

namespace empc::sim {

namespace {

// Subplex's first steps: a third of a decade, so the first simplex already spans what matters.
constexpr double kInitialStep = 0.3;
// Stop refining a multiplier below 2 % (0.01 decade): the closed loop cannot tell finer steps
// apart from the scenario's own granularity.
constexpr double kMoveTolerance = 0.01;
// A move is kept only if it lowers the training-set cost by at least this fraction: a gain
// smaller than that is within what one more scenario or seed would change, and a move that buys
// it (often to the edge of the range, in a region the training set barely visits) would make
// the weights depend on the training set's accidents, not on the engine.
constexpr double kKeepGain = 0.005;

Scheme phase_scheme(TuningPhase p) {
  return p == TuningPhase::Fb ? Scheme::Fb : Scheme::MpcFf;
}

// The training set in closed loop with the online controllers on `grid`.
class TrainingRunner {
 public:
  TrainingRunner(const grids::Grid& grid, const engine::EngineParameters& params,
                 const TuningOptions& o)
      : set_(training_set(o.training.empty() ? default_training_names() : o.training, grid, params,
                          o.seed)),
        variants_(draw_engine_variants(o.engine_variants, o.variant_spread, o.seed)),
        limits_(grid_limits(grid)),
        guard_(grid_setpoint_settings(grid).egr_smoke_guard),
        ecu_(grid_ecu_settings(grid)),
        options_(o) {
    engines_.push_back(params);
    for (const std::vector<ParameterScale>& v : variants_)
      engines_.push_back(scale_parameters(params, v));
  }

  // Every scenario's figures on every engine (the nominal one's first); a failed run
  // (formulation rejects the weights, the engine throws) gets CostTerms::failed.
  std::vector<ScenarioFigures> run(const grids::Grid& grid, Scheme scheme) const {
    std::vector<ScenarioFigures> f(runs());
    for (std::size_t i = 0; i < f.size(); ++i) {
      const std::size_t e = i / set_.size();
      f[i].scenario = set_[i % set_.size()].name + (e > 0 ? " @ variant " + std::to_string(e) : "");
      f[i].scheme = scheme_name(scheme);
      f[i].cost.failed = true;
    }
    std::unique_ptr<OnlineGrid> online;
    try {
      online = std::make_unique<OnlineGrid>(build_online_grid(grid, options_.formulation));
    } catch (const InputError&) {
      return f;  // e.g. no stabilising DARE solution for these weights
    }
    parallel_for(
        f.size(),
        [&](std::size_t i) {
          const Scenario& sc = set_[i % set_.size()];
          try {
            engine::EnginePlant plant(engines_[i / set_.size()]);
            auto ctrl = make_online_controller(*online, options_.impl);
            LoopOptions lo;
            lo.egr_guard = guard_;  // the set-point management the study runs with
            set_ecu(lo, ecu_);      // and its smoke limiter and measurement filter
            const Trace t = run_closed_loop(grid, plant, *ctrl, scheme, sc, lo);
            f[i].m =
                run_metrics(t, limits_, sc.dt_s, online->skeleton.u_max[1], actuator_range(grid));
            f[i].cost = cost_terms(f[i].m);
          } catch (const InputError&) {
            f[i].cost.failed = true;
          }
        },
        options_.threads);
    return f;
  }

  static double cost(const std::vector<ScenarioFigures>& f) {
    double j = 0;
    for (const ScenarioFigures& s : f) j += s.cost.total();
    return j / static_cast<double>(f.size());
  }

  const std::vector<Scenario>& set() const { return set_; }
  const std::vector<std::vector<ParameterScale>>& variants() const { return variants_; }
  std::size_t runs() const { return set_.size() * engines_.size(); }

 private:
  std::vector<Scenario> set_;
  std::vector<std::vector<ParameterScale>> variants_;
  std::vector<engine::EngineParameters> engines_;  // nominal, then the variants
  EngineLimits limits_;
  grids::EgrSmokeGuardSettings guard_;
  grids::EcuSettings ecu_;
  TuningOptions options_;
};

// Regions with a grid node of weight > 0 somewhere along one of the scenarios.
std::set<int> visited_regions(const grids::Grid& grid, const std::vector<Scenario>& set) {
  std::set<int> regions;
  for (const Scenario& sc : set)
    for (std::size_t k = 0; k < sc.size(); ++k) {
      const grids::BilinearCell c =
          grids::bilinear_cell(grid.n_e_rpm, grid.fuel_mg, sc.n_e_rpm[k], sc.fuel_mg[k]);
      const int corners[4][2] = {{c.i, c.j}, {c.i + 1, c.j}, {c.i, c.j + 1}, {c.i + 1, c.j + 1}};
      for (int n = 0; n < 4; ++n)
        if (c.w[static_cast<std::size_t>(n)] > 0)
          for (const grids::TuningVariant& v : grid.at(corners[n][0], corners[n][1]).tuning)
            regions.insert(v.region);
    }
  return regions;
}

// One Subplex search of a move applied to `regions` of `grid` (from their weights there); `grid`
// takes the best move if it beats `cost`, which is then updated.
TuningStep search_move(const TrainingRunner& runner, grids::Grid& grid, double& cost,
                       TuningPhase phase, const std::vector<int>& regions, int evals, double range,
                       Progress& progress) {
  TuningStep step;
  step.phase = phase;
  step.region = regions.size() == 1 ? regions[0] : -1;
  step.name =
      step.region >= 0 ? grid.regions[static_cast<std::size_t>(step.region)].name : "all regions";
  step.cost_before = step.cost_after = cost;
  const grids::Grid start = grid;
  grids::Grid trial = grid;
  auto apply = [&](const WeightMove& x) {
    for (int r : regions) {
      const auto i = static_cast<std::size_t>(r);
      trial.regions[i].weights = moved(start.regions[i].weights, phase, x);
    }
  };
  auto objective = [&](const std::vector<double>& x) {
    ++step.evals;
    // Subplex starts at the move 0, which is `grid` as it stands, whose cost the caller has: the
    // closed loop is deterministic, so running it again would only repeat the number.
    const bool start = x[0] == 0 && x[1] == 0 && x[2] == 0;
    if (!start) apply({x[0], x[1], x[2]});
    const double j = start ? cost : TrainingRunner::cost(runner.run(trial, phase_scheme(phase)));
    char note[64];
    std::snprintf(note, sizeof note, "%s %s J %.3f", phase_name(phase), step.name.c_str(), j);
    progress.tick(note);
    return j;
  };
  using Obj = decltype(objective);
  nlopt::opt opt(nlopt::LN_SBPLX, 3);
  opt.set_lower_bounds(std::vector<double>(3, -range));
  opt.set_upper_bounds(std::vector<double>(3, range));
  opt.set_maxeval(evals);
  opt.set_xtol_abs(kMoveTolerance);
  opt.set_initial_step(std::vector<double>(3, kInitialStep));
  opt.set_min_objective([](const std::vector<double>& x, std::vector<double>&,
                           void* data) { return (*static_cast<Obj*>(data))(x); },
                        &objective);
  std::vector<double> x(3, 0.0);
  double best = cost;
  try {
    opt.optimize(x, best);
  } catch (const nlopt::roundoff_limited&) {
    // x holds the best point so far
  }
  if (best < cost * (1 - kKeepGain)) {
    step.move = {x[0], x[1], x[2]};
    apply(step.move);
    grid = trial;
    cost = best;
    step.kept = true;
  }
  step.cost_after = cost;
  return step;
}

std::vector<ScenarioFigures> figures_of(const TrainingRunner& runner, const grids::Grid& grid,
                                        const std::vector<TuningPhase>& phases) {
  std::vector<ScenarioFigures> all;
  for (TuningPhase p : phases)
    for (ScenarioFigures& f : runner.run(grid, phase_scheme(p))) all.push_back(std::move(f));
  return all;
}

}  // namespace

const char* phase_name(TuningPhase p) {
  return p == TuningPhase::Fb ? "fb" : "ff";
}

std::vector<TuningPhase> parse_phases(const std::string& list, const std::string& where) {
  if (list == "fb") return {TuningPhase::Fb};
  if (list == "ff") return {TuningPhase::Ff};
  if (list == "fb,ff") return {TuningPhase::Fb, TuningPhase::Ff};
  throw InputError(where + ": expected fb, ff or fb,ff, got '" + list + "'");
}

std::vector<std::vector<ParameterScale>> draw_engine_variants(int count, double spread,
                                                              unsigned long seed) {
  // a stream of its own (the seed mixed with a constant): the random scenario draws from the seed
  // itself, and the two must not move together
  std::mt19937_64 rng(seed ^ 0x9e3779b97f4a7c15ULL);
  std::uniform_real_distribution<double> factor(1 - spread, 1 + spread);
  std::vector<std::vector<ParameterScale>> v(static_cast<std::size_t>(std::max(0, count)));
  for (std::vector<ParameterScale>& e : v)
    for (const char* name : kPerturbedParameters) e.push_back({name, factor(rng)});
  return v;
}

Eigen::Matrix2d scale_weight(const Eigen::Matrix2d& w, double a, double b) {
  const Eigen::Vector2d d(std::pow(10.0, a / 2), std::pow(10.0, b / 2));
  return d.asDiagonal() * w * d.asDiagonal();
}

grids::TuningWeights moved(const grids::TuningWeights& w, TuningPhase phase, const WeightMove& x) {
  grids::TuningWeights s = w;
  if (phase == TuningPhase::Fb) {
    s.Q_e = scale_weight(w.Q_e, 0, x[0]);
    s.R = scale_weight(w.R, x[1], x[2]);
  } else {
    s.Q_ff = scale_weight(w.Q_ff, 0, x[0]);
    s.R_ff = scale_weight(w.R_ff, x[1], x[2]);
  }
  return s;
}

TuningResult tune_weights(const grids::Grid& grid, const engine::EngineParameters& params,
                          const TuningOptions& o) {
  if (o.impl == Impl::Explicit)
    throw InputError("--impl: the tuning runs the online controllers (online, online-unblocked)");
  const auto t0 = std::chrono::steady_clock::now();
  const TrainingRunner runner(grid, params, o);
  const std::set<int> visited = visited_regions(grid, runner.set());
  TuningResult r;
  r.variants = runner.variants();
  r.impl = impl_name(o.impl);
  r.tuned = grid;
  for (std::size_t i = 0; i < grid.regions.size(); ++i) {
    r.weights_before.push_back(grid.regions[i].weights);
    r.visited.push_back(visited.count(static_cast<int>(i)) > 0);
  }
  const long per_phase =
      o.shared_evals + static_cast<long>(visited.size()) * std::max(0, o.region_evals);
  Progress progress("tuning (" + r.impl + ")", static_cast<long>(o.phases.size()) * per_phase,
                    "training-set runs", o.quiet);
  r.before = figures_of(runner, grid, o.phases);
  for (std::size_t ph = 0; ph < o.phases.size(); ++ph) {
    const TuningPhase phase = o.phases[ph];
    // The first phase starts from the grid whose figures r.before already has.
    double cost = ph == 0
                      ? TrainingRunner::cost(
                            {r.before.begin(), r.before.begin() + static_cast<long>(runner.runs())})
                      : TrainingRunner::cost(runner.run(r.tuned, phase_scheme(phase)));
    std::vector<int> all(grid.regions.size());
    for (std::size_t i = 0; i < all.size(); ++i) all[i] = static_cast<int>(i);
    r.steps.push_back(
        search_move(runner, r.tuned, cost, phase, all, o.shared_evals, o.log10_range, progress));
    if (o.region_evals > 0)
      for (int reg : visited)
        r.steps.push_back(search_move(runner, r.tuned, cost, phase, {reg}, o.region_evals,
                                      o.log10_range, progress));
  }
  progress.finish();
  r.after = figures_of(runner, r.tuned, o.phases);
  for (const grids::TuningRegion& reg : r.tuned.regions) r.weights_after.push_back(reg.weights);
  for (const TuningStep& s : r.steps) r.runs += s.evals;
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

}  // namespace empc::sim
