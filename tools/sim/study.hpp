#pragma once
// The paper's comparison (Sec. IV, Table 1) on this engine: the three schemes through one
// scenario, their tracking errors against FB only, the time beyond each engine limit, VGT
// excursions and actuator travel; optionally explicit against online (largest trajectory
// difference per scheme) and the robustness cases (perturbed engines, measurement noise). It
// writes the table as Markdown, CSV and JSON and the overlay plots into a folder and returns the
// figures, for `empc study` and `empc demo`. Runs are independent and go in parallel.
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "tools/sim/closed_loop.hpp"
#include "tools/sim/engine_overrides.hpp"
#include "tools/sim/metrics.hpp"
#include "tools/sim/online_grid.hpp"
#include "tools/sim/smoke_floor.hpp"

namespace empc::sim {

// The study's robustness cases (--robustness): each of A_vgtmax, A_egrmax and eta_tmmax up and
// down by `perturbation`, all three up and down, the VGT's area up with the EGR valve's down,
// and the nominal engine with measurement noise (`noise`).
// The engine parameters the robustness cases and the tuning's engine variants perturb: the
// effective areas of the VGT and the EGR valve and the turbine's efficiency.
inline constexpr const char* kPerturbedParameters[] = {"A_vgtmax", "A_egrmax", "eta_tmmax"};
struct RobustnessCase {
  std::string name;
  std::vector<ParameterScale> scales;
  bool noise = false;
};
std::vector<RobustnessCase> robustness_cases(double perturbation);

struct StudyOptions {
  std::filesystem::path grid, blob;  // blob: needed by the explicit impl and by compare
  std::filesystem::path weights;     // a weights file (grids/weights_file.hpp) for the online
                                     // controllers; empty: the grid's
  std::filesystem::path engine;      // empty: the shipped parameter file
  std::filesystem::path cycle;       // empty: the shipped WHTC
  std::filesystem::path out_dir;
  std::string scenario = "whtc";
  unsigned long seed = 1;  // of the random scenario
  // The ECU functions in the loop (LoopOptions::smoke_limiter_lambda, LoopOptions::filter);
  // empty: the `ecu` section of the grid's config (grid_ecu_settings).
  std::optional<grids::SmokeLimiterSettings> smoke_limiter;
  std::optional<grids::MeasurementFilterSettings> filter;
  // The x_egr set-point's smoke guard (LoopOptions::egr_guard); empty: the `setpoint` section
  // of the grid's config (grid_setpoint_settings).
  std::optional<grids::EgrSmokeGuardSettings> egr_guard;
  bool smoke_floor = false;  // also the runs with no controller (tools/sim/smoke_floor.hpp)
  Impl impl = Impl::Explicit;
  // The online controllers' formulation: that of the blob they are compared with (the CLI reads
  // it from the blob's manifest); defaults: the shipped design.
  expl::FormulationOptions formulation;
  bool compare = false;        // also run the other implementation (explicit <-> online)
  bool robustness = false;     // perturbed engines and measurement noise
  double perturbation = 0.10;  // +- this fraction
  Eigen::Vector2d noise_sd = Eigen::Vector2d(0.01, 0.005);  // bar, fraction
  std::optional<EngineLimits> limits;                       // empty: grid_limits(grid)
  bool write_traces = true, plots = true;
  bool quiet = false;    // progress on stderr
  unsigned threads = 0;  // 0: default_threads()
};

struct SchemeRow {
  std::string scheme, title;
  RunMetrics m;
  double d_e_p_im_pct = 0, d_e_x_egr_pct = 0;  // change against FB only, percent
};

struct RobustCase {
  std::string name;  // "nominal", "A_vgtmax +10%", ..., "noise"
  std::vector<SchemeRow> schemes;
};

// Explicit against online for one scheme, three ways: the two closed loops on the scenario
// (any difference grows where the loop is sensitive, e.g. limit-cycles), the other
// implementation fed the same inputs step by step (the laws' own difference), and both closed
// loops held at one grid node with set-point steps (the 1e-6 agreement).
struct CompareRow {
  std::string scheme;
  TraceDifference d;              // closed loops on the scenario
  double same_inputs_du_pct = 0;  // largest command difference on the same inputs
  TraceDifference node;           // closed loops held at the node
};

struct StudyResult {
  std::string scenario, impl;
  grids::EcuSettings ecu;                  // as the runs had it
  grids::EgrSmokeGuardSettings egr_guard;  // as the runs had it
  std::vector<SchemeRow> schemes;          // fb, lut-ff, mpc-ff
  std::vector<CompareRow> compare;         // with compare
  double node_rpm = 0, node_mg = 0;        // the node of the compare's held runs
  std::vector<RobustCase> robustness;      // with robustness
  std::vector<SmokeFloorRow> smoke_floor;  // with smoke_floor
  // The paper's ordering of the mean errors (FF MPC + FB < LUT FF + FB < FB only), per quantity.
  bool ordering_p_im = false, ordering_x_egr = false;
  std::vector<std::string> files;  // written, relative to out_dir
  double seconds = 0;              // wall time
  nlohmann::json to_json() const;
  std::string markdown() const;
  std::string csv() const;  // the scheme rows of every case (tools/sim/study_report.cpp)
};

StudyResult run_study(const StudyOptions& options);

// The three scheme rows of the table from the runs' metrics (in fb, lut-ff, mpc-ff order).
std::vector<SchemeRow> scheme_rows(const std::vector<RunMetrics>& metrics);

// The engine limits of a grid: from the config recorded in its provenance when it can be read,
// else the shipped config's (data/config/grid.json), else the defaults.
EngineLimits grid_limits(const grids::Grid& grid);

// The closed-loop set-point management of a grid's config, found as grid_limits finds the limits
// (the defaults, guard disabled, when no config can be read).
grids::SetpointSettings grid_setpoint_settings(const grids::Grid& grid);
// The same for the ECU functions in the loop (the defaults, all off, when no config can be read).
grids::EcuSettings grid_ecu_settings(const grids::Grid& grid);

}  // namespace empc::sim
