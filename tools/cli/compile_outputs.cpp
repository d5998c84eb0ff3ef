#include "tools/cli/compile_outputs.hpp"

#include <algorithm>
#include <cstdio>
#include <iomanip>
#include <ostream>

#include "common/atomic_file.hpp"
#include "explicit/blob/blob_export.hpp"
#include "explicit/blob/blob_writer.hpp"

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

nlohmann::json manifest_json(const std::string& grid, const BlobOutputArgs& a,
                             const fs::path& cache, const CompileSettings& design,
                             const expl::CompileResult& res, const expl::BlobStats& stats,
                             const Totals& t) {
  nlohmann::json controllers = nlohmann::json::array();
  for (const ControllerReport& r : res.controllers) controllers.push_back(controller_json(r));
  return {{"grid", grid},
          {"output", a.output},
          {"cache", cache.string()},
          {"scalar", a.scalar},
          {"bytes", stats.bytes},
          {"design", compile_settings_json(design)},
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
}

void print_summary(std::ostream& out, const BlobOutputArgs& a, const CompileSettings& design,
                   const expl::CompileResult& res, const expl::BlobStats& stats, const Totals& t) {
  out << std::defaultfloat << std::setprecision(3) << res.controllers.size() << " controllers ("
      << res.jobs << " distinct mpQPs, " << res.jobs_solved
      << " solved, the rest cached): " << t.regions << " regions, " << t.laws
      << " unique first-move laws, " << t.nodes << " tree nodes, depth <= " << t.max_depth << "\n"
      << "blob " << a.output << ": " << stats.bytes << " bytes (" << a.scalar << "), "
      << stats.controllers << " distinct controllers, compiled in " << res.seconds << " s\n";
  if (t.left_out)
    out << t.left_out << " regions thinner than --min-radius " << design.min_radius
        << " (unit box) left out of the trees; the largest error inside them is "
        << t.left_out_max_error << "\n";
  if (t.incomplete)
    out << "warning: " << t.incomplete
        << " partitions are incomplete (time limit); `empc verify` will show the holes\n";
}

}  // namespace

void add_blob_output_options(CLI::App& c, BlobOutputArgs& a) {
  c.add_option("-o,--output", a.output, "controller blob to write")->capture_default_str();
  c.add_option("--scalar", a.scalar, "float64 or float32")->capture_default_str();
  c.add_option("--c-export", a.c_stem, "also write STEM.c and STEM.h holding the blob");
  c.add_option("--hex", a.hex, "also write the blob as Intel HEX");
  c.add_option("--report", a.report, "write the per-controller report as JSON");
}

fs::path default_cache_dir(const std::string& blob) {
  return fs::path(blob).parent_path() / "empc-cache";
}

void write_compile_outputs(const std::string& grid, const BlobOutputArgs& a, const fs::path& cache,
                           const CompileSettings& design, const expl::CompileResult& res,
                           bool quiet, const Output& out) {
  const expl::BlobScalar scalar = expl::parse_blob_scalar(a.scalar, "--scalar");
  BlobOutputArgs named = a;  // the scalar as the blob writer names it
  named.scalar = expl::blob_scalar_name(scalar);
  expl::BlobStats stats;
  const std::vector<std::uint8_t> blob = expl::write_blob(res.table, scalar, &stats);
  expl::write_blob_file(a.output, blob);
  if (!a.c_stem.empty()) expl::export_blob_c(a.c_stem, blob);
  if (!a.hex.empty()) expl::export_blob_hex(a.hex, blob);

  const Totals t = totals(res);
  const nlohmann::json report = manifest_json(grid, named, cache, design, res, stats, t);
  // The manifest next to the blob tells `empc verify` (and a reader) how it was built.
  write_file_atomic(manifest_path(a.output), report.dump(1) + "\n");
  if (!a.report.empty()) write_file_atomic(a.report, report.dump(1) + "\n");

  if (!quiet && !out.json()) print_controllers(out.text(), res);
  print_summary(out.text(), named, design, res, stats, t);
  out.emit(report);
}

}  // namespace empc::cli
