// `empc verify GRID BLOB`: the blob's first moves against the online QP at sampled parameters
// and at every region's Chebyshev centre (explicit/verify/verify_grid.hpp). The design is read from
// the compile's manifest next to the blob, so the same mpQPs are rebuilt; exit 1 if any check
// fails.
#include <cstdio>
#include <filesystem>
#include <iomanip>
#include <ostream>

#include "common/atomic_file.hpp"
#include "common/error.hpp"
#include "explicit/verify/verify_grid.hpp"
#include "grids/grid.hpp"
#include "tools/cli/app.hpp"
#include "tools/cli/compile_options.hpp"

namespace empc::cli {
namespace {

namespace fs = std::filesystem;

struct VerifyArgs {
  std::string grid, blob, blob32, cache, report;
  long samples = 100000;
  long independent_max_candidates = expl::VerifyOptions().independent_max_candidates;
  bool no_independent = false;
  double tol = expl::VerifyOptions().tol;
  std::uint64_t seed = 1;
  unsigned threads = 0;
  bool quiet = false, json = false;
};

std::vector<std::uint8_t> read_bytes(const std::string& path) {
  const std::string s = read_file(path);
  return std::vector<std::uint8_t>(s.begin(), s.end());
}

// The regions each controller's compile left out of its tree (manifests of older compiles have
// none listed).
void read_left_out(const nlohmann::json& m, const std::string& manifest, expl::VerifyOptions& o) {
  if (!m.contains("per_controller") || !m["per_controller"].is_array()) return;
  for (const nlohmann::json& c : m["per_controller"]) {
    if (!c.is_object() || !c.contains("left_out")) continue;
    const std::string where = manifest + ": per_controller " + c.value("name", std::string());
    if (!c["left_out"].is_array())
      throw InputError(where + ": key 'left_out': expected a list of regions");
    std::vector<expl::LeftOutRegion> regions;
    for (const nlohmann::json& r : c["left_out"])
      regions.push_back(expl::left_out_from_json(r, where + " left_out"));
    o.left_out[{c.at("point").get<int>(), c.at("variant").get<int>(),
                c.at("kind").get<std::string>() == "FB" ? 0 : 1}] = std::move(regions);
  }
}

void print_report(const Output& out, const expl::VerifyReport& r, const expl::VerifyOptions& o,
                  double tol) {
  out.text() << std::defaultfloat << std::setprecision(3) << "verified " << r.controllers
             << " controllers at " << r.points << " points: " << r.samples
             << " sampled parameters and " << r.centres << " region centres against the online QP\n"
             << "  max error " << r.max_error << " (tolerance " << tol << "), " << r.uncovered
             << " uncovered, " << r.infeasible << " infeasible samples";
  if (r.float32_max_error >= 0)
    out.text() << ", float32 max error " << r.float32_max_error << " ("
               << r.float32_max_error_not_steep
               << " where the QP's move is not steep within float32's rounding of theta)";
  out.text() << "\n";
  if (r.independent)
    out.text() << "  independent enumeration: " << r.independent_centres
               << " region centres against the exact QP, " << r.independent_wrong
               << " wrong, max error " << r.independent_max_error << " (" << r.independent_skipped
               << " controllers skipped: more than " << o.independent_max_candidates
               << " candidate sets)\n";
  out.text() << "  left out of the trees (thinner than --min-radius): " << r.left_out_regions
             << " regions, max error inside them " << r.left_out_max_error << "\n";
  if (r.controllers_without_centres)
    out.text() << "  note: " << r.controllers_without_centres
               << " controllers had no region centres in the cache ("
               << o.compile.cache_dir.string() << "); only the samples checked them\n";
}

void run_verify(const VerifyArgs& a) {
  const Output out(a.json);
  const grids::Grid grid = grids::load_grid(a.grid);
  const std::string manifest = manifest_path(a.blob);
  const nlohmann::json m = read_manifest(a.blob);
  expl::VerifyOptions o;
  o.compile = compile_options(compile_settings_from_json(m["design"], manifest + " design"));
  o.compile.cache_dir =
      !a.cache.empty() ? fs::path(a.cache) : fs::path(m.value("cache", std::string()));
  if (m.contains("per_controller") && m["per_controller"].is_array())
    for (const nlohmann::json& c : m["per_controller"])
      if (c.is_object() && c.contains("key") && c["key"].is_string() && c.contains("point") &&
          c.contains("variant") && c.contains("kind") && c["kind"].is_string())
        o.centre_keys[{c["point"].get<int>(), c["variant"].get<int>(),
                       c["kind"].get<std::string>() == "FB" ? 0 : 1}] = c["key"];
  read_left_out(m, manifest, o);
  o.samples = a.samples;
  o.independent = !a.no_independent;
  o.independent_max_candidates = a.independent_max_candidates;
  o.tol = a.tol;
  o.seed = a.seed;
  o.threads = a.threads;
  o.quiet = a.quiet;
  const std::vector<std::uint8_t> blob = read_bytes(a.blob);
  std::vector<std::uint8_t> blob32;
  if (!a.blob32.empty()) blob32 = read_bytes(a.blob32);
  const expl::VerifyReport r =
      expl::verify_blob(grid, blob, a.blob32.empty() ? nullptr : &blob32, o);
  const bool ok = r.ok(a.tol);
  print_report(out, r, o, a.tol);
  out.text() << (ok ? "PASS" : "FAIL") << " in " << r.seconds << " s\n";
  nlohmann::json j = r.to_json();
  j["ok"] = ok;
  j["tol"] = a.tol;
  if (!a.report.empty()) write_file_atomic(a.report, j.dump(1) + "\n");
  out.emit(j);
  if (!ok) throw Exit(kExitFailure, "");
}

}  // namespace

void register_verify(CLI::App& app) {
  CLI::App* v = app.add_subcommand("verify", "Verify a controller blob against the online QP");
  auto a = std::make_shared<VerifyArgs>();
  v->add_option("grid", a->grid, "grid file the blob was compiled from")
      ->required()
      ->check(CLI::ExistingFile);
  v->add_option("blob", a->blob, "controller blob (float64)")->required()->check(CLI::ExistingFile);
  v->add_option("--float32", a->blob32, "the same compile in float32: its error is reported")
      ->check(CLI::ExistingFile);
  v->add_option("--samples", a->samples, "sampled parameters per controller")
      ->capture_default_str();
  v->add_option("--independent-max-candidates", a->independent_max_candidates,
                "largest number of candidate active sets the independent enumeration tries per "
                "controller (larger problems are skipped and counted)")
      ->capture_default_str();
  v->add_flag("--no-independent", a->no_independent,
              "skip the check at the centres of an independent enumeration of the regions");
  v->add_option("--tol", a->tol, "largest allowed error of a first move")->capture_default_str();
  v->add_option("--seed", a->seed, "sampling seed")->capture_default_str();
  v->add_option("--cache", a->cache, "compile cache with the region centres (default: manifest's)");
  v->add_option("--report", a->report, "also write the JSON report to this file");
  v->add_option("--threads", a->threads, "worker threads (default: all cores)");
  v->add_flag("--quiet", a->quiet, "no progress lines");
  v->add_flag("--json", a->json, "print a JSON report on stdout");
  v->callback([a] { run_verify(*a); });
}

}  // namespace empc::cli
