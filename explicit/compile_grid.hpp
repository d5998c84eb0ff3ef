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
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "explicit/controller_table.hpp"
#include "explicit/formulate/mpc_mpqp.hpp"
#include "explicit/formulate/point_from_grid.hpp"
#include "explicit/locate/left_out.hpp"
#include "explicit/locate/tree.hpp"
#include "explicit/reduce/reduce.hpp"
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
  int lattice_leaves = 0;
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

// A compile split over machines (docs/compile.md "Sharded compile"). The distinct mpQPs are
// numbered in compile_grid's order (FB before FF, points row-major, a point's variants in
// variant_order); shard K of N takes those numbered K, K + N, K + 2N, ...: the same share on
// every machine, and each shard a mix of large and small problems. A shard stores its results
// in options.cache_dir exactly as compile_grid does (the cache entry is the partial result), and
// link_grid assembles them into the table compile_grid would have returned.
struct ShardEntry {
  std::string key, name;  // the cache key and the mpQP's name
  bool solved = false;    // solved by this shard (false: found in its cache)
};
struct ShardResult {
  std::vector<ShardEntry> entries;  // the shard's distinct mpQPs, in their order
  int jobs = 0;                     // distinct mpQPs of the whole compile
  int jobs_solved = 0;
  long regions = 0;
  double seconds = 0;
};
// InputError unless 0 <= index < count and options.cache_dir is set.
ShardResult compile_shard(const grids::Grid& grid, const CompileOptions& options, int index,
                          int count);

// Where link_grid finds one distinct mpQP's result: the cache directory its shard wrote, and
// whether the shard solved it (the linked report then says solved, as a one-shot compile would).
struct LinkSource {
  std::filesystem::path dir;
  bool solved = false;
};
// The one-shot compile's result from the shards' entries, keyed by cache key: nothing is solved.
// Each entry is copied into options.cache_dir (when set and not the entry's own directory), so
// that `empc verify` finds every region centre there. InputError naming the distinct mpQPs no
// source holds, a source this grid and design do not pose, or an entry that cannot be read.
CompileResult link_grid(const grids::Grid& grid, const CompileOptions& options,
                        const std::map<std::string, LinkSource>& sources);

// The 128-bit hash of the cache keys, over any bytes (hex): shards name their grid file by it.
std::string content_hash(std::string_view bytes);
// The SHA-256 of the solver's and the compiler's source this build was made from.
std::string compiler_code_hash();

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
