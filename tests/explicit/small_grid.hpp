#pragma once
// Small grids for the compiler's driver tests, with the fixture's point (point_fixture.hpp) as
// the model: the model and operating point vary per source point; points above full load carry
// a source's values, as the grid builder does, and pose the same mpQPs.
#include <filesystem>
#include <string>

#include "explicit/compile_grid.hpp"
#include "grids/grid.hpp"
#include "point_fixture.hpp"

namespace empc::test {

// Point (i, j) with the values of source point `src` (feasible: its own source).
inline grids::GridPoint small_point(const expl::PointModel& base, const grids::Grid& grid, int i,
                                    int j, int src, bool feasible) {
  grids::GridPoint p;
  p.i = i;
  p.j = j;
  p.n_e_rpm = grid.n_e_rpm[static_cast<std::size_t>(i)];
  p.fuel_mg = grid.fuel_mg[static_cast<std::size_t>(j)];
  p.feasible = feasible;
  p.carried_from = feasible ? -1 : src;
  p.A = base.A * (1.0 - 0.02 * src);
  p.B = base.B * (1.0 + 0.1 * src);
  p.B_f = Eigen::Vector2d(0.004, -0.001);
  p.x_ss = base.x_ss + Eigen::Vector2d(0.3 * src, -0.04 * src);
  p.r = p.x_ss;
  p.u_ss = base.u_ss + Eigen::Vector2d(5.0 * src, -4.0 * src);
  p.u_min = base.u_min;
  p.u_max = base.u_max;
  p.C = base.C;
  p.d = base.d;
  p.tuning.push_back({0, 0.0, 1.0});
  return p;
}

inline grids::TuningRegion small_region(const expl::PointModel& base) {
  grids::TuningRegion region;
  region.name = "all";
  region.weights.Q_e = base.fb.Qe;
  region.weights.R = base.fb.R;
  region.weights.Q_ff = base.ff.Q;
  region.weights.R_ff = base.ff.R;
  return region;
}

// A 2 x 2 grid: nodes 0..2 feasible, node 3 above full load carrying node 0's values.
inline grids::Grid small_grid() {
  const expl::PointModel base = test_point();
  grids::Grid grid;
  grid.n_e_rpm = {1000, 1500};
  grid.fuel_mg = {60, 120};
  grid.regions.push_back(small_region(base));
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j) {
      const int k = 2 * i + j;
      grid.points.push_back(small_point(base, grid, i, j, k < 3 ? k : 0, k < 3));
    }
  return grid;
}

// A grid of the file's shape (9 x 11, so that `empc compile` reads it) with `sources` feasible
// points (the first ones, row-major) and every other point above full load carrying the values
// of point k mod `sources`: 2 x `sources` distinct mpQPs for 198 controllers. Every point is
// compiled with region 0's weights (its tuning variant), as in small_grid.
inline grids::Grid file_shaped_grid(int sources) {
  const expl::PointModel base = test_point();
  grids::Grid grid;
  for (int i = 0; i < grids::kSpeeds; ++i) grid.n_e_rpm.push_back(500.0 + 200.0 * i);
  for (int j = 0; j < grids::kFuels; ++j) grid.fuel_mg.push_back(10.0 + 24.0 * j);
  grid.full_load_fuel_mg.assign(grids::kSpeeds, grid.fuel_mg.back());
  for (int l = 0; l < static_cast<int>(base.C.rows()); ++l)
    grid.limit_names.push_back("limit " + std::to_string(l));
  constexpr int kRegions = 7;  // the file's rule (paper, Sec. III-A): slices in speed here
  for (int r = 0; r < kRegions; ++r) {
    grids::TuningRegion region = small_region(base);
    region.name = "slice " + std::to_string(r);
    region.n_e_lo = 400.0 + 300.0 * r;
    region.n_e_hi = region.n_e_lo + 300.0;
    region.fuel_hi = 300;
    region.x_egr_hi = 1;
    grid.regions.push_back(region);
  }
  for (int i = 0; i < grids::kSpeeds; ++i)
    for (int j = 0; j < grids::kFuels; ++j) {
      const int k = i * grids::kFuels + j;
      grid.points.push_back(small_point(base, grid, i, j, k % sources, k < sources));
    }
  return grid;
}

// The small design both grids are compiled with: the shipped design's shape, a short horizon.
inline expl::CompileOptions small_design() {
  expl::CompileOptions o;
  o.formulation.design.N = 10;
  o.formulation.design.blocking.lengths = {1};
  o.formulation.design.constrained_steps = {1, 10};
  o.quiet = true;
  return o;
}

// An empty directory under the system's temporary directory.
inline std::filesystem::path fresh_temp_dir(const std::string& name) {
  const std::filesystem::path d = std::filesystem::temp_directory_path() / name;
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

}  // namespace empc::test
