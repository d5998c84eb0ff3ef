// `empc compile GRID -o BLOB`: every grid point's FB and FF MPC into the controller blob, with the
// per-controller report (regions, unique first-move laws, tree nodes, depth, bytes), the
// C-array and Intel HEX exports, and `--export-mpqp DIR` for other mpQP tools. With
// `--shard K/N`, one share of the distinct mpQPs into the cache and a shard manifest, for
// `empc link` (cmd_link.cpp).
#include <filesystem>
#include <iomanip>
#include <ostream>

#include "common/error.hpp"
#include "explicit/blob/blob_writer.hpp"
#include "explicit/compile_grid.hpp"
#include "explicit/formulate/export_mpqp.hpp"
#include "grids/grid.hpp"
#include "tools/cli/app.hpp"
#include "tools/cli/compile_options.hpp"
#include "tools/cli/compile_outputs.hpp"
#include "tools/cli/compile_study.hpp"
#include "tools/cli/shard_manifest.hpp"

namespace empc::cli {
namespace {

namespace fs = std::filesystem;

struct CompileArgs {
  std::string grid, export_dir, cache, shard;
  BlobOutputArgs blob;
  bool no_cache = false, quiet = false, json = false, study = false;
  CompileSettings settings;
  StudyArgs study_args;
};

void export_mpqps(const grids::Grid& grid, const expl::CompileOptions& o, const fs::path& dir,
                  const Output& out) {
  int files = 0;
  for (int idx = 0; idx < static_cast<int>(grid.points.size()); ++idx)
    for (int v : expl::variant_order(grid.points[static_cast<std::size_t>(idx)]).variants) {
      const expl::PointModel model = expl::point_model(grid, idx, v, o.formulation);
      files += static_cast<int>(expl::export_point_mpqps(model, dir).size());
    }
  out.text() << "wrote " << files << " mpQP files to " << dir.string() << "\n";
  out.emit({{"export_dir", dir.string()}, {"files", files}});
}

// One share of the distinct mpQPs into the cache, then the shard's manifest next to its entries.
void run_shard(const CompileArgs& a, const grids::Grid& grid, const expl::CompileOptions& o,
               const Output& out) {
  const auto [k, n] = parse_shard(a.shard);
  if (!a.blob.c_stem.empty() || !a.blob.hex.empty() || !a.blob.report.empty())
    throw InputError(
        "option --shard: a shard writes no blob; give --c-export, --hex and --report "
        "to `empc link`");
  if (a.no_cache)
    throw InputError(
        "option --shard: expected a cache directory (--cache DIR), not --no-cache: "
        "the shard's results are its cache entries");
  const expl::ShardResult res = expl::compile_shard(grid, o, k, n);
  const ShardManifest m = write_shard_manifest(o.cache_dir, k, n, a.grid, a.settings, res);
  out.text() << std::defaultfloat << std::setprecision(3) << "shard " << k << "/" << n << ": "
             << res.entries.size() << " of " << res.jobs << " distinct mpQPs (" << res.jobs_solved
             << " solved, the rest cached), " << res.regions << " regions, in " << res.seconds
             << " s; manifest " << m.path.string() << "\n";
  out.emit({{"shard", k},
            {"shards", n},
            {"manifest", m.path.string()},
            {"distinct_mpqps", res.jobs},
            {"entries", res.entries.size()},
            {"solved", res.jobs_solved},
            {"regions", res.regions},
            {"seconds", res.seconds}});
}

void run_compile(const CompileArgs& a) {
  const Output out(a.json);
  const grids::Grid grid = grids::load_grid(a.grid);
  expl::CompileOptions o = compile_options(a.settings);
  o.quiet = a.quiet;
  if (!a.shard.empty() && (a.study || !a.export_dir.empty()))
    throw InputError("option --shard: expected a compile, not --study or --export-mpqp");
  if (!a.export_dir.empty()) return export_mpqps(grid, o, a.export_dir, out);
  if (a.study) return out.emit(run_compile_study(grid, a.settings, a.study_args, out.text()));
  expl::parse_blob_scalar(a.blob.scalar, "--scalar");  // a bad name fails before the solve
  if (!a.no_cache)
    o.cache_dir = a.cache.empty() ? default_cache_dir(a.blob.output) : fs::path(a.cache);
  if (!a.shard.empty()) return run_shard(a, grid, o, out);
  const expl::CompileResult res = expl::compile_grid(grid, o);
  write_compile_outputs(a.grid, a.blob, o.cache_dir, a.settings, res, a.quiet, out);
}

}  // namespace

void register_compile(CLI::App& app) {
  CLI::App* c = app.add_subcommand(
      "compile", "Compile every grid point's FB and FF MPC into a controller blob");
  auto a = std::make_shared<CompileArgs>();
  c->add_option("grid", a->grid, "grid file (from `empc grid build`)")
      ->required()
      ->check(CLI::ExistingFile);
  add_blob_output_options(*c, a->blob);
  c->add_option(
      "--export-mpqp", a->export_dir,
      "write each point's FB and FF mpQP as canonical JSON into DIR (and compile nothing)");
  c->add_option("--cache", a->cache, "cache directory (default: empc-cache next to the blob)");
  c->add_flag("--no-cache", a->no_cache, "solve every mpQP again");
  c->add_option("--shard", a->shard,
                "K/N: solve only the distinct mpQPs numbered K modulo N into the cache, with the "
                "manifest shard-K-of-N.json there, and write no blob (`empc link` assembles it)");
  add_compile_settings(*c, a->settings);
  c->add_flag("--study", a->study,
              "the move-blocking trade-off table at one point (and compile nothing)");
  c->add_option(
      "--study-point", a->study_args.point,
      "row-major grid index of the study (default: the feasible point nearest the middle)");
  c->add_option("--study-time-limit", a->study_args.time_limit_s, "seconds per design's mpQP")
      ->capture_default_str();
  c->add_option("--study-output", a->study_args.output, "also write the table as Markdown");
  c->add_option("--study-max-blocks", a->study_args.max_blocks,
                "designs with 1 to this many move blocks")
      ->check(CLI::Range(1, 5))
      ->capture_default_str();
  c->add_option("--study-engine", a->study_args.engine,
                "engine parameter file of the study's engine runs (default: the grid's engine)")
      ->check(CLI::ExistingFile);
  c->add_flag("--quiet", a->quiet, "no progress lines and no per-controller table");
  c->add_flag("--json", a->json, "print a JSON report on stdout");
  c->callback([a] { run_compile(*a); });
}

}  // namespace empc::cli
