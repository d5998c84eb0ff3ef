// `empc demo -o DIR`: the whole pipeline on the shipped engine and defaults (or the user's files):
// grid (cached by its inputs), compile (cached per controller), verify, the WHTC study with the
// explicit controllers, and an index.md linking the tables and plots. Each stage is the same
// command a user would run by hand, invoked in-process, so the demo cannot drift from the tools.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>

#include "common/atomic_file.hpp"
#include "common/error.hpp"
#include "tools/cli/app.hpp"
#include "tools/cli/compile_options.hpp"

namespace empc::cli {
namespace {

namespace fs = std::filesystem;

struct DemoArgs {
  std::string dir = "out", engine, config, cycle;
  long verify_samples = 10000;
  bool json = false;
  CompileSettings settings;
};

// FNV-1a over the inputs that determine the grid: its cache key.
std::string inputs_key(const std::vector<std::string>& parts) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (const std::string& part : parts) {
    for (unsigned char c : part) h = (h ^ c) * 0x100000001b3ULL;
    h = (h ^ 0xffu) * 0x100000001b3ULL;
  }
  std::ostringstream s;
  s << std::hex << std::setw(16) << std::setfill('0') << h;
  return s.str();
}

std::string source_file(const std::string& given, const char* shipped) {
  return given.empty() ? (fs::path(EMPC_SOURCE_DIR) / shipped).string() : given;
}

// Runs one command in-process. A failed stage ends the demo, except where `may_fail` (a failed
// verification is a finding to report in the index, not a reason to stop).
int stage(const char* what, const std::vector<std::string>& args, bool may_fail = false) {
  std::fprintf(stderr, "demo: %s\n", what);
  std::vector<std::string> argv_s = {"empc"};
  argv_s.insert(argv_s.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& s : argv_s) argv.push_back(s.data());
  const int rc = run(static_cast<int>(argv.size()), argv.data());
  if (rc != 0 && !may_fail) {
    std::string cmd;
    for (std::size_t i = 0; i < argv_s.size(); ++i) cmd += (i ? " " : "") + argv_s[i];
    throw Exit(kExitFailure, "demo: stage failed (exit " + std::to_string(rc) + "): " + cmd);
  }
  return rc;
}

std::vector<std::string> settings_args(const CompileSettings& s) {
  auto list = [](const std::vector<int>& v) {
    std::string out;
    for (std::size_t i = 0; i < v.size(); ++i) out += (i ? "," : "") + std::to_string(v[i]);
    return out;
  };
  std::vector<std::string> a = {"--horizon",      std::to_string(s.horizon),
                                "--blocks",       list(s.blocks),
                                "--theta-margin", std::to_string(s.envelope_margin),
                                "--time-limit",   std::to_string(s.time_limit_s)};
  if (!s.steps.empty()) a.insert(a.end(), {"--steps", list(s.steps)});
  if (s.threads) a.insert(a.end(), {"--threads", std::to_string(s.threads)});
  if (s.merge) a.push_back("--merge");
  return a;
}

nlohmann::json read_json(const fs::path& path) {
  return nlohmann::json::parse(read_file(path));
}

void run_demo(const DemoArgs& a) {
  const auto t0 = std::chrono::steady_clock::now();
  const Output out(a.json);
  compile_options(a.settings);  // fail on bad settings before any work
  const fs::path dir = a.dir;
  fs::create_directories(dir);
  const std::string engine = source_file(a.engine, "data/engine/wahlstrom_eriksson_2011.json");
  const std::string config = source_file(a.config, "data/config/grid.json");
  const std::string cycle = source_file(a.cycle, "data/cycles/whtc.csv");
  const std::string grid = (dir / "grid.json").string();
  const std::string blob = (dir / "controllers.blob").string();
  const std::string blob32 = (dir / "controllers_f32.blob").string();
  const std::string cache = (dir / "empc-cache").string();

  // 1. The grid, rebuilt only when the engine, the config or empc changed.
  const std::string key = inputs_key({EMPC_VERSION, read_file(engine), read_file(config)});
  const fs::path key_file = dir / "grid.json.inputs";
  bool grid_cached = fs::exists(grid) && fs::exists(key_file) && read_file(key_file) == key;
  if (grid_cached) {
    std::fprintf(stderr, "demo: [1/4] grid: cached (%s, same engine and config)\n", grid.c_str());
  } else {
    stage("[1/4] grid: calibration and LPV identification at 99 points",
          {"grid", "build", "-o", grid, "--engine", engine, "--config", config});
    write_file_atomic(key_file, key);
  }
  stage("grid plots", {"grid", "plot", grid, "-o", (dir / "grid").string()});

  // 2. Compile (per-controller cache), float64 for verification and float32 for the ECU.
  std::vector<std::string> c64 = {"compile", grid,       "-o",
                                  blob,      "--cache",  cache,
                                  "--quiet", "--report", (dir / "compile_report.json").string()};
  const std::vector<std::string> sa = settings_args(a.settings);
  c64.insert(c64.end(), sa.begin(), sa.end());
  stage("[2/4] compile: FB and FF mpQPs of every point", c64);
  std::vector<std::string> c32 = {"compile",
                                  grid,
                                  "-o",
                                  blob32,
                                  "--cache",
                                  cache,
                                  "--quiet",
                                  "--scalar",
                                  "float32",
                                  "--c-export",
                                  (dir / "controllers_f32").string(),
                                  "--hex",
                                  (dir / "controllers_f32.hex").string()};
  c32.insert(c32.end(), sa.begin(), sa.end());
  stage("compile: float32 blob, C arrays and Intel HEX (from the cache)", c32);

  // 3. Verify against the online QP.
  const fs::path verify_file = dir / "verify_report.json";
  fs::remove(verify_file);
  const bool verified =
      stage("[3/4] verify: explicit first moves against the online QP",
            {"verify", grid, blob, "--float32", blob32, "--samples",
             std::to_string(a.verify_samples), "--quiet", "--report", verify_file.string()},
            true) == 0;
  if (!fs::exists(verify_file))
    throw Exit(kExitFailure, "demo: the verification did not run (see the error above)");

  // 4. The WHTC study with the explicit controllers.
  stage("[4/4] study: the three schemes on the WHTC with the explicit controllers",
        {"study", "--scenario", "whtc", "--grid", grid, "--blob", blob, "--engine", engine,
         "--cycle", cycle, "--compare", "-o", (dir / "study").string()});

  const nlohmann::json compile = read_json(dir / "compile_report.json");
  const nlohmann::json verify = read_json(dir / "verify_report.json");
  const nlohmann::json compile32 = read_json(manifest_path(blob32));
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  std::ostringstream md;
  md << "# empc demo\n\n"
     << "The whole pipeline on `" << engine << "` with grid config `" << config << "` and cycle `"
     << cycle << "`, in " << std::fixed << std::setprecision(0) << seconds << " s.\n\n"
     << "## Grid\n\n[grid.json](grid.json) (99 points; `empc grid show grid.json` prints the fit "
        "table). Heat maps: [grid/](grid/).\n\n"
     << "## Controllers\n\n"
     << "| | value |\n|---|---|\n"
     << "| controllers (FB + FF, with tuning variants) | " << compile["controllers"] << " |\n"
     << "| critical regions | " << compile["regions"] << " (largest " << compile["max_regions"]
     << ") |\n"
     << "| unique first-move laws | " << compile["unique_laws"] << " |\n"
     << "| tree nodes / worst depth | " << compile["tree_nodes"] << " / " << compile["max_depth"]
     << " |\n"
     << "| blob float64 | [controllers.blob](controllers.blob), " << compile["bytes"]
     << " bytes |\n"
     << "| blob float32 | [controllers_f32.blob](controllers_f32.blob), " << compile32["bytes"]
     << " bytes; [C source](controllers_f32.c), [header](controllers_f32.h), "
        "[Intel HEX](controllers_f32.hex) |\n"
     << "| compile report | [compile_report.json](compile_report.json) |\n\n"
     << "## Verification against the online QP\n\n"
     << "| | value |\n|---|---|\n"
     << "| sampled parameters | " << verify["samples"] << " (" << a.verify_samples
     << " per controller) |\n"
     << "| region centres | " << verify["centres"] << " |\n"
     << "| max error (float64) | " << verify["max_error"] << " |\n"
     << "| uncovered | " << verify["uncovered"] << " |\n"
     << "| max error (float32) | " << verify["float32_max_error"] << " |\n"
     << "| result | " << (verified ? "PASS" : "**FAIL**: see the report") << " |\n"
     << "| report | [verify_report.json](verify_report.json) |\n\n"
     << "## WHTC study (explicit controllers)\n\n";
  const fs::path table = dir / "study" / "study_whtc.md";
  if (fs::exists(table)) md << read_file(table) << "\n";
  md << "Files and plots: [study/](study/).\n";
  for (const auto& e : fs::directory_iterator(dir / "study"))
    if (e.path().extension() == ".png")
      md << "\n![" << e.path().stem().string() << "](study/" << e.path().filename().string()
         << ")\n";
  write_file_atomic(dir / "index.md", md.str());
  out.text() << "demo: done in " << std::setprecision(0) << seconds << " s; open "
             << (dir / "index.md").string() << "\n";
  out.emit({{"dir", dir.string()},
            {"seconds", seconds},
            {"grid_cached", grid_cached},
            {"compile",
             {{"regions", compile["regions"]},
              {"bytes_float64", compile["bytes"]},
              {"bytes_float32", compile32["bytes"]},
              {"seconds", compile["seconds"]}}},
            {"verify",
             {{"ok", verified},
              {"samples", verify["samples"]},
              {"max_error", verify["max_error"]},
              {"uncovered", verify["uncovered"]},
              {"float32_max_error", verify["float32_max_error"]}}},
            {"index", (dir / "index.md").string()}});
}

}  // namespace

void register_demo(CLI::App& app) {
  CLI::App* d = app.add_subcommand("demo", "The whole pipeline: grid, compile, verify, WHTC study");
  auto a = std::make_shared<DemoArgs>();
  d->add_option("-o,--output", a->dir, "output folder (caches live there too)")
      ->capture_default_str();
  d->add_option("--engine", a->engine, "engine parameter file (default: the shipped one)")
      ->check(CLI::ExistingFile);
  d->add_option("--config", a->config, "grid config (default: the shipped one)")
      ->check(CLI::ExistingFile);
  d->add_option("--cycle", a->cycle, "drive cycle CSV (default: the shipped WHTC)")
      ->check(CLI::ExistingFile);
  d->add_option("--verify-samples", a->verify_samples, "sampled parameters per controller")
      ->capture_default_str();
  add_compile_settings(*d, a->settings);
  d->add_flag("--json", a->json, "print a JSON summary on stdout");
  d->callback([a] { run_demo(*a); });
}

}  // namespace empc::cli
