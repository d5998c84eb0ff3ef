#include "grids/grid_build.hpp"

#include <chrono>
#include <cmath>
#include <mutex>
#include <stdexcept>

#include "common/error.hpp"
#include "common/parallel.hpp"
#include "common/progress.hpp"
#include "grids/calibration.hpp"
#include "grids/excitation.hpp"
#include "grids/identification.hpp"
#include "grids/limits.hpp"
#include "grids/static_gain.hpp"
#include "grids/tolerances.hpp"

namespace empc::grids {

namespace {

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// A pool of per-thread objects (plant clones, steady-state models): each parallel item borrows
// one and gives it back, so no two threads ever share one.
template <class T>
class Pool {
 public:
  void add(T* item) { free_.push_back(item); }
  T* take() {
    std::lock_guard<std::mutex> lock(mutex_);
    if (free_.empty()) throw std::logic_error("Pool: more borrowers than items");
    T* p = free_.back();
    free_.pop_back();
    return p;
  }
  void give(T* p) {
    std::lock_guard<std::mutex> lock(mutex_);
    free_.push_back(p);
  }

 private:
  std::mutex mutex_;
  std::vector<T*> free_;
};

// Borrows for one scope.
template <class T>
struct Borrowed {
  Pool<T>& pool;
  T* item;
  explicit Borrowed(Pool<T>& p) : pool(p), item(p.take()) {}
  ~Borrowed() { pool.give(item); }
  Borrowed(const Borrowed&) = delete;
  Borrowed& operator=(const Borrowed&) = delete;
};

Grid build_grid_impl(const GridConfig& config, const Plant& prototype,
                     Pool<const SteadyStateModel>& models, unsigned threads,
                     const BuildOptions& options, BuildStats* stats);

std::string fmt(double v, int digits = 1) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

}  // namespace

void identify_point(GridPoint& p, Plant& plant, const GridConfig& config) {
  const auto& es = config.excitation;
  const int n_train = static_cast<int>(std::lround(es.train_s / config.dt_s));
  const int n_valid = static_cast<int>(std::lround(es.valid_s / config.dt_s));
  const unsigned seed = es.seed ^ (0x9E3779B9u * static_cast<unsigned>(p.i * kFuels + p.j + 1));
  // The experiment moves the actuators within their limits (those the MPCs get), not within the
  // calibration's search box: the calibration keeps its set-points a margin inside the limits
  // precisely so that the feedback, and hence the experiment, can act both ways.
  const double fuel_hi = full_load_fuel(config, p.n_e_rpm);
  const Excitation ex = make_excitation(p.u_ss, p.w_ss, config.dt_s, n_train + n_valid, es,
                                        config.u_min, config.u_max, fuel_hi, seed);
  const Record rec = run_experiment(plant, p.n_e_rpm, p.u_ss, p.w_ss, ex, config.dt_s);
  const OperatingPoint op{p.x_ss, p.u_ss, p.w_ss};
  const auto nt = static_cast<std::size_t>(n_train);
  const auto nv = static_cast<std::size_t>(n_train + n_valid);
  const Identified id = identify(rec, op, 0, nt);
  p.rank = id.rank;
  // The least-squares model of eq. 1, refined on the free-run error of the same training data.
  const Fit ls_free = free_run_fit(id.model, op, rec, nt, nv);
  p.fit_free_ls_p_im = ls_free.p_im;
  p.fit_free_ls_x_egr = ls_free.x_egr;
  // With a positive gain_prior_weight, prior knowledge joins: the static gain over the
  // excitation's range from the engine's steady states (docs/grid.md, "Static-gain prior"). With
  // 0 the refinement is the plain output-error one from the least-squares start.
  Refined refined;
  if (es.gain_prior_weight > 0) {
    const Eigen::Vector3d amp(es.amp_egr_pct, es.amp_vgt_pct, es.amp_fuel_rel * p.w_ss);
    const StaticGain gain = measure_static_gain(plant, p.n_e_rpm, p.u_ss, p.w_ss, amp, config.u_min,
                                                config.u_max, fuel_hi);
    GainPrior prior;
    prior.G = gain.G;
    prior.amp = gain.step / 2;  // the half range actually covered (0 where not measured)
    prior.weight = es.gain_prior_weight;
    refined = identify_with_gain_prior(id, op, rec, 0, nt, prior).refined;
  } else {
    refined = refine_output_error(id.model, op, rec, 0, nt);
  }
  p.A = refined.model.A;
  p.B = refined.model.B;
  p.B_f = refined.model.B_f;
  const Fit one = one_step_fit(refined.model, op, rec, nt, nv);
  const Fit free = free_run_fit(refined.model, op, rec, nt, nv);
  p.fit_onestep_p_im = one.p_im;
  p.fit_onestep_x_egr = one.x_egr;
  p.fit_free_p_im = free.p_im;
  p.fit_free_x_egr = free.x_egr;
  p.spectral_radius = spectral_radius(p.A);
  const StateLimits lim = remap_limits(rec, op, 0, nt, config.limits);
  p.C = lim.C;
  p.d = lim.d;
  p.lambda_grad = lim.lambda_grad;
  p.lambda_r2 = lim.lambda_r2;
  p.u_min = config.u_min;
  p.u_max = config.u_max;
  if (id.rank < 5)
    p.warnings.push_back("identification regressors have rank " + std::to_string(id.rank) +
                         " < 5 (an input or state did not move)");
  if (!(p.spectral_radius < 1.0))
    p.warnings.push_back("identified A is not stable (spectral radius " +
                         fmt(p.spectral_radius, 4) + ")");
  if (!(lim.d(0) - p.C.row(0).dot(p.x_ss) >= 0))
    p.warnings.push_back("the smoke-limit row is violated at the set-point");
}

void carry_infeasible(std::vector<GridPoint>& points) {
  std::vector<int> feasible;
  for (std::size_t k = 0; k < points.size(); ++k)
    if (points[k].feasible) feasible.push_back(static_cast<int>(k));
  if (feasible.empty()) throw std::runtime_error("grid: no feasible point to carry values from");
  for (auto& p : points) {
    if (p.feasible) continue;
    int best = -1;
    long best_key = 0;
    for (int k : feasible) {
      const GridPoint& q = points[static_cast<std::size_t>(k)];
      const long di = q.i - p.i, dj = q.j - p.j;
      // Distance first, then prefer the lower fuel, then the lower speed.
      const long key = (di * di + dj * dj) * 10000 + (dj + 50) * 100 + (di + 50);
      if (best < 0 || key < best_key) {
        best = k;
        best_key = key;
      }
    }
    const GridPoint& q = points[static_cast<std::size_t>(best)];
    GridPoint c = q;
    c.i = p.i;
    c.j = p.j;
    c.n_e_rpm = p.n_e_rpm;
    c.fuel_mg = p.fuel_mg;
    c.feasible = false;
    c.carried_from = best;
    c.note = p.note;
    c.calibration_note.clear();  // the note is the source's; `note` says where it came from
    c.tuning = p.tuning;
    c.warnings = q.warnings;
    p = std::move(c);
  }
}

Grid build_grid(const GridConfig& config, const Plant& prototype, const SteadyStateModel& model,
                const BuildOptions& options, BuildStats* stats) {
  const unsigned threads = options.threads ? options.threads : default_threads();
  Pool<const SteadyStateModel> models;
  for (unsigned k = 0; k < threads; ++k) models.add(&model);
  return build_grid_impl(config, prototype, models, threads, options, stats);
}

Grid build_grid(const GridConfig& config, const Plant& prototype, const SteadyFactory& make_steady,
                const BuildOptions& options, BuildStats* stats) {
  const unsigned threads = options.threads ? options.threads : default_threads();
  std::vector<std::unique_ptr<SteadyStateModel>> owned;
  Pool<const SteadyStateModel> models;
  for (unsigned k = 0; k < threads; ++k) {
    owned.push_back(make_steady());
    models.add(owned.back().get());
  }
  return build_grid_impl(config, prototype, models, threads, options, stats);
}

namespace {

// A feasible calibration's set-point, feedforward and steady state into its grid point.
void take_calibration(GridPoint& p, const CalibrationResult& c) {
  p.calibration_note = c.note;
  p.feasible = true;
  p.u_ss = c.u;
  p.x_ss = Eigen::Vector2d(c.steady.y.p_im_Pa / 1e5, c.steady.y.x_egr);
  p.r = p.x_ss;
  p.lambda_ss = c.steady.y.lambda_O;
  p.p_em_ss_bar = c.steady.y.p_em_Pa / 1e5;
  p.omega_t_ss_rad_s = c.steady.y.omega_t_rad_s;
}

// Calibration of every point: one speed row per task, fuel rising, each point warm-started from
// (and pulled towards) the previous one. Once the smoke limit cannot be met at some fuel, more
// fuel cannot meet it either. A margin the engine cannot give is the config's error, named with
// the point. Returns the steady-state evaluations used.
long calibrate_grid(std::vector<GridPoint>& points, const GridConfig& config,
                    Pool<const SteadyStateModel>& models, unsigned threads, bool quiet) {
  std::mutex count_mutex;
  long evaluations = 0;
  std::vector<std::string> margin_errors(kPoints);  // per point, set by its own task only
  Progress progress("grid calibrate", kPoints, "points", quiet);
  parallel_for(
      kSpeeds,
      [&](std::size_t i) {
        const Borrowed<const SteadyStateModel> model(models);
        Eigen::Vector2d warm;
        bool have_warm = false, failed = false;
        long evals = 0;
        for (int j = 0; j < kFuels; ++j) {
          const std::size_t k = i * kFuels + static_cast<std::size_t>(j);
          GridPoint& p = points[k];
          const double full = full_load_fuel(config, p.n_e_rpm);
          if (p.fuel_mg > full * (1 + tol::kRoundoffSlack)) {
            p.note =
                "above the full-load curve (" + fmt(full) + " mg at " + fmt(p.n_e_rpm, 0) + " rpm)";
          } else if (failed) {
            p.note = "above the smoke-limited full load (a lower fuel of this speed failed)";
          } else {
            const Eigen::Vector2d* prev = have_warm ? &warm : nullptr;
            const CalibrationResult c =
                calibrate_point(*model.item, p.n_e_rpm, p.fuel_mg, config.calibration, prev,
                                config.calibration.smooth_weight > 0 ? prev : nullptr);
            evals += c.evaluations;
            margin_errors[k] = c.margin_error;
            failed = !c.margin_error.empty() || !c.feasible;
            if (!failed) {
              take_calibration(p, c);
              warm = c.u;
              have_warm = true;
            } else if (c.margin_error.empty()) {
              p.note = "calibration: " + c.note;
            }
          }
          progress.tick(fmt(p.n_e_rpm, 0) + " rpm " + fmt(p.fuel_mg) + " mg: " +
                        (p.feasible ? "u_ss (" + fmt(p.u_ss(0)) + ", " + fmt(p.u_ss(1)) +
                                          ") %, x_egr " + fmt(p.x_ss(1), 3)
                                    : std::string("infeasible")));
        }
        std::lock_guard<std::mutex> lock(count_mutex);
        evaluations += evals;
      },
      threads);
  progress.finish();
  for (std::size_t k = 0; k < margin_errors.size(); ++k)
    if (!margin_errors[k].empty())
      throw InputError(config.source + ": point (" + std::to_string(points[k].i) + ", " +
                       std::to_string(points[k].j) + ") " + fmt(points[k].n_e_rpm, 0) + " rpm " +
                       fmt(points[k].fuel_mg) + " mg: " + margin_errors[k]);
  return evaluations;
}

// LPV identification of every feasible point, one plant clone per thread.
void identify_grid(std::vector<GridPoint>& points, const GridConfig& config, const Plant& prototype,
                   unsigned threads, bool quiet) {
  std::vector<std::size_t> todo;
  for (std::size_t k = 0; k < points.size(); ++k)
    if (points[k].feasible) todo.push_back(k);
  if (todo.empty())
    throw std::runtime_error(
        "grid build: no point could be calibrated (check the config's "
        "calibration constraints and the full-load curve)");
  {
    std::vector<std::unique_ptr<Plant>> clones;
    Pool<Plant> pool;
    for (unsigned k = 0; k < threads; ++k) {
      clones.push_back(prototype.clone());
      pool.add(clones.back().get());
    }
    Progress progress("grid identify", static_cast<long>(todo.size()), "points", quiet);
    parallel_for(
        todo.size(),
        [&](std::size_t t) {
          GridPoint& p = points[todo[t]];
          {
            const Borrowed<Plant> plant(pool);
            identify_point(p, *plant.item, config);
          }
          progress.tick(fmt(p.n_e_rpm, 0) + " rpm " + fmt(p.fuel_mg) + " mg: free-run fit " +
                        fmt(p.fit_free_p_im) + " / " + fmt(p.fit_free_x_egr) + " %");
        },
        threads);
    progress.finish();
  }
}

Grid build_grid_impl(const GridConfig& config, const Plant& prototype,
                     Pool<const SteadyStateModel>& models, unsigned threads,
                     const BuildOptions& options, BuildStats* stats) {
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<GridPoint> points(kPoints);
  for (int i = 0; i < kSpeeds; ++i)
    for (int j = 0; j < kFuels; ++j) {
      GridPoint& p = points[static_cast<std::size_t>(i * kFuels + j)];
      p.i = i;
      p.j = j;
      p.n_e_rpm = config.n_e_rpm[static_cast<std::size_t>(i)];
      p.fuel_mg = config.fuel_mg[static_cast<std::size_t>(j)];
      p.w_ss = p.fuel_mg;
      p.u_min = config.u_min;
      p.u_max = config.u_max;
    }

  const long evaluations = calibrate_grid(points, config, models, threads, options.quiet);
  const double t_cal = seconds_since(t0);

  identify_grid(points, config, prototype, threads, options.quiet);
  for (auto& p : points)
    p.tuning = tuning_variants(config.tuning, p.n_e_rpm, p.fuel_mg, p.feasible ? p.x_ss(1) : 0.0);
  carry_infeasible(points);
  // Carried points take their tuning from their own (speed, fuel) and the carried set-point.
  for (auto& p : points)
    if (!p.feasible) p.tuning = tuning_variants(config.tuning, p.n_e_rpm, p.fuel_mg, p.x_ss(1));

  Grid g;
  g.dt_s = config.dt_s;
  g.n_e_rpm = config.n_e_rpm;
  g.fuel_mg = config.fuel_mg;
  for (double n : config.n_e_rpm) g.full_load_fuel_mg.push_back(full_load_fuel(config, n));
  g.limit_names = {"smoke_lambda", "p_im_max"};
  g.regions = config.tuning.regions;
  g.boundary_band = config.tuning.boundary_band;
  g.margin_pct = config.calibration.margin;
  g.points = std::move(points);
  int feasible = 0;
  for (const auto& p : g.points) feasible += p.feasible ? 1 : 0;
  const double total = seconds_since(t0);
  g.provenance = {{"config", config.source},
                  {"engine", options.engine},
                  {"threads", threads},
                  {"build_seconds", total},
                  {"calibration_seconds", t_cal},
                  {"steady_state_evaluations", evaluations},
                  {"feasible_points", feasible},
                  {"excitation",
                   {{"train_s", config.excitation.train_s},
                    {"valid_s", config.excitation.valid_s},
                    {"levels", config.excitation.levels},
                    {"seed", config.excitation.seed}}}};
  if (stats) {
    stats->calibration_s = t_cal;
    stats->identification_s = total - t_cal;
    stats->total_s = total;
    stats->steady_evaluations = evaluations;
    stats->feasible = feasible;
  }
  return g;
}

}  // namespace

}  // namespace empc::grids
