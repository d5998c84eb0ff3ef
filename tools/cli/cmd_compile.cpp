// `empc compile GRID -o BLOB`: every grid point's FB and FF MPC into the controller blob, with the
// per-controller report (regions, unique first-move laws, tree nodes, depth, bytes), the
// C-array and Intel HEX exports, and `--export-mpqp DIR` for other mpQP tools.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <iomanip>
#include <ostream>

#include "common/atomic_file.hpp"
#include "common/error.hpp"
#include "explicit/blob_export.hpp"
#include "explicit/blob_writer.hpp"
#include "explicit/compile_grid.hpp"
#include "explicit/export_mpqp.hpp"
#include "grids/grid.hpp"
#include "tools/cli/app.hpp"
#include "tools/cli/compile_options.hpp"
#include "tools/cli/compile_study.hpp"

namespace empc::cli {
namespace {

namespace fs = std::filesystem;
using expl::ControllerReport;

nlohmann::json controller_json(const ControllerReport& r) {
  nlohmann::json left_out = nlohmann::json::array();
  for (const expl::LeftOutRegion& region : r.left_out) left_out.push_back(left_out_json(region));
  return {{"point", r.point},
          {"variant", r.variant},
          {"kind", expl::to_string(r.kind)},
          {"name", r.name},
          {"n", r.n},
          {"m", r.m},
          {"p", r.p},
          {"regions", r.regions},
          {"complete", r.complete},
          {"unique_laws", r.unique_laws},
          {"located_regions", r.located_regions},
          {"tree_nodes", r.nodes},
          {"depth", r.depth},
          {"unresolved_leaves", r.unresolved_leaves},
          {"bytes_float64", r.bytes_float64},
          {"bytes_float32", r.bytes_float32},
          {"solve_seconds", r.solve_seconds},
          {"tree_seconds", r.tree_seconds},
          {"cached", r.cached},
          {"key", r.key},
          {"left_out", left_out}};
}

void print_controllers(std::ostream& out, const expl::CompileResult& res) {
  out << "point                             kind  n   m  regions  laws  nodes depth  bytes(f32)  "
         "seconds\n";
  for (const ControllerReport& r : res.controllers) {
    char line[200];
    std::snprintf(line, sizeof line, "%-32s  %-3s %2d %3d %8ld %5d %6d %5d %11zu %8.2f%s%s\n",
                  r.name.c_str(), expl::to_string(r.kind), r.n, r.m, r.regions, r.unique_laws,
                  r.nodes, r.depth, r.bytes_float32, r.solve_seconds + r.tree_seconds,
                  r.cached ? " cached" : "", r.complete ? "" : " INCOMPLETE");
    out << line;
  }
}

struct Totals {
  long regions = 0, laws = 0, nodes = 0, incomplete = 0, unresolved = 0;
  int max_depth = 0;
  long max_regions = 0;
  long left_out = 0;
  double left_out_max_error = 0;
};

Totals totals(const expl::CompileResult& res) {
  Totals t;
  for (const ControllerReport& r : res.controllers) {
    t.regions += r.regions;
    t.laws += r.unique_laws;
    t.nodes += r.nodes;
    t.incomplete += !r.complete;
    t.unresolved += r.unresolved_leaves;
    t.max_depth = std::max(t.max_depth, r.depth);
    t.max_regions = std::max(t.max_regions, r.regions);
    t.left_out += static_cast<long>(r.left_out.size());
    for (const expl::LeftOutRegion& region : r.left_out)
      t.left_out_max_error = std::max(t.left_out_max_error, region.max_error);
  }
  return t;
}

struct CompileArgs {
  std::string grid, output = "controllers.blob", scalar = "float64", c_stem, hex, export_dir,
                    report, cache;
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

void run_compile(const CompileArgs& a) {
  const Output out(a.json);
  const grids::Grid grid = grids::load_grid(a.grid);
  expl::CompileOptions o = compile_options(a.settings);
  o.quiet = a.quiet;
  if (!a.export_dir.empty()) return export_mpqps(grid, o, a.export_dir, out);
  if (a.study) return out.emit(run_compile_study(grid, a.settings, a.study_args, out.text()));
  const expl::BlobScalar scalar = expl::parse_blob_scalar(a.scalar, "--scalar");
  if (!a.no_cache)
    o.cache_dir =
        a.cache.empty() ? fs::path(a.output).parent_path() / "empc-cache" : fs::path(a.cache);

  const expl::CompileResult res = expl::compile_grid(grid, o);
  expl::BlobStats stats;
  const std::vector<std::uint8_t> blob = expl::write_blob(res.table, scalar, &stats);
  expl::write_blob_file(a.output, blob);
  if (!a.c_stem.empty()) expl::export_blob_c(a.c_stem, blob);
  if (!a.hex.empty()) expl::export_blob_hex(a.hex, blob);

  const Totals t = totals(res);
  nlohmann::json controllers = nlohmann::json::array();
  for (const ControllerReport& r : res.controllers) controllers.push_back(controller_json(r));
  const nlohmann::json report = {{"grid", a.grid},
                                 {"output", a.output},
                                 {"cache", o.cache_dir.string()},
                                 {"scalar", expl::blob_scalar_name(scalar)},
                                 {"bytes", stats.bytes},
                                 {"design", compile_settings_json(a.settings)},
                                 {"controllers", res.controllers.size()},
                                 {"distinct_mpqps", res.jobs},
                                 {"solved", res.jobs_solved},
                                 {"regions", t.regions},
                                 {"max_regions", t.max_regions},
                                 {"unique_laws", t.laws},
                                 {"tree_nodes", t.nodes},
                                 {"max_depth", t.max_depth},
                                 {"incomplete", t.incomplete},
                                 {"unresolved_leaves", t.unresolved},
                                 {"left_out_regions", t.left_out},
                                 {"left_out_max_error", t.left_out_max_error},
                                 {"blob_controllers", stats.controllers},
                                 {"blob_controllers_shared", stats.controllers_shared},
                                 {"blob_tree_nodes", stats.tree_nodes},
                                 {"blob_splits", stats.splits},
                                 {"blob_hyperplanes", stats.hyperplanes},
                                 {"blob_laws", stats.laws},
                                 {"seconds", res.seconds},
                                 {"per_controller", controllers}};
  // The manifest next to the blob tells `empc verify` (and a reader) how it was built.
  write_file_atomic(manifest_path(a.output), report.dump(1) + "\n");
  if (!a.report.empty()) write_file_atomic(a.report, report.dump(1) + "\n");

  if (!a.quiet && !a.json) print_controllers(out.text(), res);
  out.text() << std::defaultfloat << std::setprecision(3) << res.controllers.size()
             << " controllers (" << res.jobs << " distinct mpQPs, " << res.jobs_solved
             << " solved, the rest cached): " << t.regions << " regions, " << t.laws
             << " unique first-move laws, " << t.nodes << " tree nodes, depth <= " << t.max_depth
             << "\n"
             << "blob " << a.output << ": " << stats.bytes << " bytes ("
             << expl::blob_scalar_name(scalar) << "), " << stats.controllers
             << " distinct controllers, compiled in " << res.seconds << " s\n";
  if (t.left_out)
    out.text() << t.left_out << " regions thinner than --min-radius " << a.settings.min_radius
               << " (unit box) left out of the trees; the largest error inside them is "
               << t.left_out_max_error << "\n";
  if (t.incomplete)
    out.text() << "warning: " << t.incomplete
               << " partitions are incomplete (time limit); `empc verify` will show the holes\n";
  out.emit(report);
}

}  // namespace

void register_compile(CLI::App& app) {
  CLI::App* c = app.add_subcommand(
      "compile", "Compile every grid point's FB and FF MPC into a controller blob");
  auto a = std::make_shared<CompileArgs>();
  c->add_option("grid", a->grid, "grid file (from `empc grid build`)")
      ->required()
      ->check(CLI::ExistingFile);
  c->add_option("-o,--output", a->output, "controller blob to write")->capture_default_str();
  c->add_option("--scalar", a->scalar, "float64 or float32")->capture_default_str();
  c->add_option("--c-export", a->c_stem, "also write STEM.c and STEM.h holding the blob");
  c->add_option("--hex", a->hex, "also write the blob as Intel HEX");
  c->add_option(
      "--export-mpqp", a->export_dir,
      "write each point's FB and FF mpQP as canonical JSON into DIR (and compile nothing)");
  c->add_option("--report", a->report, "write the per-controller report as JSON");
  c->add_option("--cache", a->cache, "cache directory (default: empc-cache next to the blob)");
  c->add_flag("--no-cache", a->no_cache, "solve every mpQP again");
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
