#pragma once
// The compiler's driver: every grid point's FB and FF MPC (and each tuning-region variant a
// point needs) condensed, solved as an mpQP, reduced to its first move and located by a tree,
// then assembled into the ControllerTable the blob writer serializes.
//
// Work is one job per distinct mpQP: points that carry a neighbour's values (above full load)
// pose the same problem as their source and share its job. Jobs run in parallel over the cores,
// each single-threaded, largest expected first. With a cache directory, each job's result is
// stored under a hash of everything that determines it (the mpQP's numbers, the solver, reduction
// and tree options, the compiler version), so an unchanged point is never solved twice.
#include <filesystem>
#include <string>
#include <vector>

#include "explicit/controller_table.hpp"
#include "explicit/left_out.hpp"
#include "explicit/mpc_mpqp.hpp"
#include "explicit/point_from_grid.hpp"
#include "explicit/reduce.hpp"
#include "explicit/tree.hpp"
#include "grids/grid.hpp"
#include "mpqp/solver.hpp"

namespace empc::expl {

struct CompileOptions {
  FormulationOptions formulation;
  double time_limit_s = 0;  // per mpQP; 0 = none. An incomplete partition is reported.
  // Regions with a Chebyshev radius below this (unit-box coordinates: theta scaled to [-1, 1]
  // per parameter, the units verify reports) are left out of the tree, and each is reported
  // with the error the tree makes inside it (left_out.hpp). The solver always finds every region
  // down to its own min_radius (SolverOptions, 1e-12): a region it did not find could not be
  // reported.
  double min_radius = 0;
  ReduceOptions reduce;
  TreeOptions tree;
  std::filesystem::path cache_dir;  // empty: no cache
  unsigned threads = 0;             // 0: all cores
  bool quiet = false;
  std::vector<int> points;  // row-major indices to compile; empty: all. The others get no trees.
};

// One compiled controller (per point, variant and kind).
struct ControllerReport {
  int point = 0, variant = 0;
  MpcKind kind = MpcKind::Fb;
  std::string name;
  int n = 0, m = 0, p = 0;  // mpQP size
  long regions = 0;
  bool complete = true;  // false: the solver hit its time limit (the partition has holes)
  int unique_laws = 0, located_regions = 0, nodes = 0, depth = 0, unresolved_leaves = 0;
  std::size_t bytes_float64 = 0, bytes_float32 = 0;
  double solve_seconds = 0, tree_seconds = 0;
  bool cached = false;  // taken from the cache (or from an identical job of this run)
  std::string key;      // the cache key
  std::vector<LeftOutRegion> left_out;  // regions thinner than min_radius, not in the tree
};

struct CompileResult {
  ControllerTable table;
  std::vector<ControllerReport> controllers;
  int jobs = 0, jobs_solved = 0;  // distinct mpQPs, and those solved (not from the cache)
  double seconds = 0;
};

CompileResult compile_grid(const grids::Grid& grid, const CompileOptions& options);

// One controller's compile step: the mpQP solved (single-threaded), the regions thinner than
// options.min_radius left out, the rest reduced to the first move (nu = 2) and located by a tree;
// each left-out region with the error the tree makes inside it.
struct CompiledController {
  mpqp::Partition partition;  // every region the solver found, the left-out ones included
  mpqp::SolverStats stats;
  TreeBuild tree;
  std::vector<LeftOutRegion> left_out;
};
CompiledController compile_controller(const mpqp::Problem& problem, const CompileOptions& options);

// The variants a point's table holds, in the runtime's order (ascending x_egr ranges), and the
// split between them (docs/blob.md: variant 1 applies when measured x_egr >= split; > 1 when
// the point has one variant). At most two are kept: the one holding the set-point and its
// nearest neighbour.
struct VariantOrder {
  std::vector<int> variants;  // indices into GridPoint::tuning
  double x_egr_split = 2.0;
};
VariantOrder variant_order(const grids::GridPoint& point);

// The tables of one grid node without controllers (model, steady state), as the blob needs them.
GridNodeTables node_tables(const grids::GridPoint& point);

// The regions' Chebyshev centres a compile stored for a controller (p numbers per region, the
// partition's region order), or empty when the cache holds none. InputError on a damaged file.
std::filesystem::path centres_path(const std::filesystem::path& dir, const std::string& key);
std::vector<double> load_centres(const std::filesystem::path& dir, const std::string& key, int p);

// The cache key of one controller: a 128-bit hash (hex) of the mpQP's numbers and the options.
std::string controller_key(const mpqp::Problem& problem, const CompileOptions& options);

}  // namespace empc::expl
