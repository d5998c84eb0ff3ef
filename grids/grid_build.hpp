#pragma once
// Builds the whole grid from an engine: calibration of every point at or below the full-load
// curve, an identification experiment at every feasible point (one Plant clone per thread),
// validation fits, limit remapping, tuning variants, and the carrying of values into infeasible
// points. Progress per point on stderr (empc::Progress); both phases run on empc::parallel_for.
#include <functional>
#include <memory>
#include <string>

#include "grids/grid.hpp"
#include "grids/grid_config.hpp"
#include "grids/plant.hpp"

namespace empc::grids {

struct BuildOptions {
  unsigned threads = 0;  // 0 = empc::default_threads()
  bool quiet = false;    // no progress lines
  std::string engine;    // what the plant is (for the provenance)
};

struct BuildStats {
  double calibration_s = 0, identification_s = 0, total_s = 0;
  long steady_evaluations = 0;
  int feasible = 0;
};

// `model.steady` is called from several threads at once, so it must be thread-safe; `prototype`
// is only cloned (one clone per thread).
Grid build_grid(const GridConfig& config, const Plant& prototype, const SteadyStateModel& model,
                const BuildOptions& options = {}, BuildStats* stats = nullptr);

// For steady-state models that are not thread-safe: one instance per thread from the factory.
using SteadyFactory = std::function<std::unique_ptr<SteadyStateModel>()>;
Grid build_grid(const GridConfig& config, const Plant& prototype, const SteadyFactory& make_steady,
                const BuildOptions& options = {}, BuildStats* stats = nullptr);

// Identification, validation and limits of one calibrated point (used by build_grid; exposed for
// tests). `point` must have i, j, n_e_rpm, fuel_mg, x_ss, u_ss, w_ss set.
void identify_point(GridPoint& point, Plant& plant, const GridConfig& config);

// Copies model, operating point, limits, fits and calibration results into every infeasible
// point from its nearest feasible point (in grid indices; ties go to lower fuel, then lower
// speed). Throws std::runtime_error if no point is feasible.
void carry_infeasible(std::vector<GridPoint>& points);

}  // namespace empc::grids
