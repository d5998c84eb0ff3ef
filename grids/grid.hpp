#pragma once
// The operating grid in memory: what `empc grid build` produces and the explicit compiler reads.
// Everything is in model units (docs/conventions.md): x = [p_im bar, x_egr fraction],
// u = [u_egr %, u_vgt %], fuel w in mg per cycle and cylinder. Points are row-major, speed first:
// point (i, j) is points[i * kFuels + j].
#include <Eigen/Dense>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "grids/grid_config.hpp"
#include "grids/tuning_regions.hpp"

namespace empc::grids {

constexpr int kGridFileVersion = 2;  // 2: calibration margins and notes

struct GridPoint {
  int i = 0, j = 0;  // speed index, fuel index
  double n_e_rpm = 0, fuel_mg = 0;
  // Feasible: at or below the full-load curve and the calibration met its constraints. An
  // infeasible point carries every value from the nearest feasible point (carried_from is that
  // point's index), so interpolation stays defined; its fits are those of the source point.
  bool feasible = false;
  int carried_from = -1;
  std::string note;  // why infeasible, or empty
  // For a feasible point: what the calibration had to give up (a reduced lambda margin near
  // full load, a set-point nearer a stop than Grid::margin_pct and the constraint that forced
  // it), or empty.
  std::string calibration_note;

  // LPV model (eq. 1) and operating point.
  Eigen::Matrix2d A = Eigen::Matrix2d::Zero(), B = Eigen::Matrix2d::Zero();
  Eigen::Vector2d B_f = Eigen::Vector2d::Zero();
  Eigen::Vector2d x_ss{0, 0}, u_ss{0, 0}, r{0, 0};  // r = x_ss (set-point)
  double w_ss = 0;                                  // = fuel_mg for a feasible point

  // State limits C x <= d (rows named in Grid::limit_names) and input limits.
  Eigen::MatrixXd C;
  Eigen::VectorXd d;
  Eigen::Vector2d u_min{0, 20}, u_max{100, 100};

  // Calibration outcome (steady state at u_ss).
  double lambda_ss = 0, p_em_ss_bar = 0, omega_t_ss_rad_s = 0;
  Eigen::Vector2d lambda_grad{0, 0};  // d lambda / dx of the smoke-limit remapping
  double lambda_r2 = 0;               // quality of that remapping (NaN if lambda did not vary)

  // Validation on held-out data (percent; NaN = output did not vary, undefined).
  double fit_onestep_p_im = 0, fit_onestep_x_egr = 0, fit_free_p_im = 0, fit_free_x_egr = 0;
  // Free-run fit of the plain one-step least-squares model before the output-error refinement.
  double fit_free_ls_p_im = 0, fit_free_ls_x_egr = 0;
  double spectral_radius = 0;
  int rank = 0;  // of the identification regressors (5 = every channel excited)

  // Tuning variants: the region containing the set-point first, then neighbours within the band.
  std::vector<TuningVariant> tuning;
  std::vector<std::string> warnings;
};

struct Grid {
  int version = kGridFileVersion;
  double dt_s = 0.02;
  std::vector<double> n_e_rpm, fuel_mg;   // kSpeeds, kFuels
  std::vector<double> full_load_fuel_mg;  // at each speed node
  std::vector<std::string> limit_names;
  std::vector<TuningRegion> regions;
  double boundary_band = 0;
  // The calibration's wanted distance of u_ss from the actuator stops (%, per actuator).
  Eigen::Vector2d margin_pct{0, 0};
  std::vector<GridPoint> points;      // kPoints, row-major
  std::vector<std::string> warnings;  // from loading: unstable A and the like, naming the point
  nlohmann::json provenance;          // config, engine, build time (free-form, informational)

  const GridPoint& at(int i, int j) const {
    return points[static_cast<std::size_t>(i * kFuels + j)];
  }
};

// The file: {"format": "empc-grid", "version": 1, "units": {...}, ...}; see docs/grid.md.
nlohmann::json grid_to_json(const Grid& grid);
void save_grid(const Grid& grid, const std::filesystem::path& path);

// Strict: a grid that is not 9 x 11, a missing field, a wrong shape, a non-finite entry or a
// point out of order raises InputError naming file, key and point. An identified A with spectral
// radius >= 1 at a point is a warning (in Grid::warnings and the point's warnings), not an error:
// the FF MPC of that point would drift, and the compiler must decide.
Grid load_grid(const std::filesystem::path& path);
Grid grid_from_json(const nlohmann::json& doc, const std::string& source);

}  // namespace empc::grids
