// `empc grid build | show | plot`: the operating grid (calibration, LPV identification, limits,
// tuning) from the engine model, its report, and heat maps of it.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iomanip>
#include <ostream>
#include <sstream>

#include "common/error.hpp"
#include "common/json_read.hpp"
#include "common/parallel.hpp"
#include "grids/calibration_summary.hpp"
#include "grids/grid.hpp"
#include "grids/grid_build.hpp"
#include "grids/grid_config.hpp"
#include "grids/grid_summary.hpp"
#include "tools/cli/app.hpp"
#include "tools/engine/engine_plant.hpp"
#include "tools/engine/engine_steady.hpp"
#include "tools/plot/plot.hpp"

namespace empc::cli {

namespace {

namespace fs = std::filesystem;
using grids::Grid;
using grids::GridPoint;

fs::path default_config() {
  return fs::path(EMPC_SOURCE_DIR) / "data" / "config" / "grid.json";
}

nlohmann::json nullable(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
}

std::string pct(double v) {
  if (!std::isfinite(v)) return "   n/a";
  char b[16];
  std::snprintf(b, sizeof b, "%6.1f", v);
  return b;
}

nlohmann::json quantiles_json(const grids::FitQuantiles& q) {
  return {{"min", q.min},
          {"p10", q.p10},
          {"median", q.median},
          {"max", q.max},
          {"undefined", q.undefined}};
}

nlohmann::json summary_json(const Grid& g, const grids::FitSummary& s) {
  nlohmann::json worst = nlohmann::json::array();
  for (int k : s.worst) {
    const GridPoint& p = g.points[static_cast<std::size_t>(k)];
    worst.push_back({{"index", k},
                     {"n_e_rpm", p.n_e_rpm},
                     {"fuel_mg", p.fuel_mg},
                     {"fit_free_p_im", nullable(p.fit_free_p_im)},
                     {"fit_free_x_egr", nullable(p.fit_free_x_egr)}});
  }
  return {{"feasible_points", s.feasible},
          {"goal_percent", s.goal_percent},
          {"meeting_goal", s.meeting_goal},
          {"fraction_meeting_goal", s.fraction_meeting_goal},
          {"goal_met", s.fraction_meeting_goal >= 0.9},
          {"unstable_points", s.unstable},
          {"fit_free_p_im", quantiles_json(s.free_p_im)},
          {"fit_free_x_egr", quantiles_json(s.free_x_egr)},
          {"fit_onestep_p_im", quantiles_json(s.onestep_p_im)},
          {"fit_onestep_x_egr", quantiles_json(s.onestep_x_egr)},
          {"worst", worst}};
}

void print_summary(std::ostream& out, const Grid& g, const grids::FitSummary& s) {
  out << "free-run fit >= " << s.goal_percent << " % for both outputs at " << s.meeting_goal
      << " of " << s.feasible << " feasible points (" << std::fixed << std::setprecision(1)
      << 100.0 * s.fraction_meeting_goal
      << " %; goal 90 %: " << (s.fraction_meeting_goal >= 0.9 ? "met" : "NOT met") << ")\n";
  const auto line = [&](const char* name, const grids::FitQuantiles& q) {
    out << "  " << std::left << std::setw(18) << name << std::right << " min " << pct(q.min)
        << "  p10 " << pct(q.p10) << "  median " << pct(q.median) << "  max " << pct(q.max);
    if (q.undefined) out << "  (" << q.undefined << " undefined)";
    out << "\n";
  };
  line("free-run p_im", s.free_p_im);
  line("free-run x_egr", s.free_x_egr);
  line("one-step p_im", s.onestep_p_im);
  line("one-step x_egr", s.onestep_x_egr);
  out << "worst points (free-run p_im / x_egr %):";
  for (int k : s.worst) {
    const GridPoint& p = g.points[static_cast<std::size_t>(k)];
    out << "\n  " << std::setprecision(0) << p.n_e_rpm << " rpm " << p.fuel_mg
        << " mg: " << pct(p.fit_free_p_im) << " / " << pct(p.fit_free_x_egr);
  }
  out << "\n";
  if (s.unstable) out << s.unstable << " feasible points have an unstable identified A\n";
}

void print_table(std::ostream& out, const Grid& g) {
  out << "  n_e   fuel  feas   p_im  x_egr   u_egr  u_vgt  margin e/v   lambda  rho(A)  onestep "
         "p/x     free p/x       region\n";
  for (const GridPoint& p : g.points) {
    char b[256];
    const Eigen::Vector2d m = grids::point_margin(p);
    // '*': nearer a stop than the calibration's margin (the note below says why).
    const char* flag = p.feasible && grids::below_margin(g, p) ? "*" : " ";
    std::snprintf(b, sizeof b,
                  "%5.0f %6.1f  %-4s %6.3f %6.3f  %6.1f %6.1f  %5.1f %5.1f%s  %6.2f  %6.4f  ",
                  p.n_e_rpm, p.fuel_mg, p.feasible ? "yes" : "no", p.x_ss(0), p.x_ss(1), p.u_ss(0),
                  p.u_ss(1), m(0), m(1), flag, p.lambda_ss, p.spectral_radius);
    out << b << pct(p.fit_onestep_p_im) << pct(p.fit_onestep_x_egr) << "  " << pct(p.fit_free_p_im)
        << pct(p.fit_free_x_egr) << "   ";
    for (std::size_t v = 0; v < p.tuning.size(); ++v)
      out << (v ? "+" : "") << p.tuning[v].region + 1;
    if (!p.feasible) out << "   (from " << p.carried_from << ": " << p.note << ")";
    out << "\n";
  }
  for (const GridPoint& p : g.points)
    if (p.feasible && !p.calibration_note.empty())
      out << "  note " << std::fixed << std::setprecision(0) << p.n_e_rpm << " rpm " << p.fuel_mg
          << " mg: " << p.calibration_note << "\n";
}

std::string point_label(const Grid& g, int k) {
  if (k < 0) return "-";
  const GridPoint& p = g.points[static_cast<std::size_t>(k)];
  char b[64];
  std::snprintf(b, sizeof b, "%.0f rpm %.0f mg", p.n_e_rpm, p.fuel_mg);
  return b;
}

void print_calibration(std::ostream& out, const Grid& g, const grids::CalibrationSummary& c) {
  out << std::fixed << std::setprecision(1) << "actuator margins: wanted " << c.margin_pct(0)
      << " / " << c.margin_pct(1) << " % (EGR / VGT), smallest " << c.min_margin(0) << " / "
      << c.min_margin(1) << " %, " << c.below_margin
      << " feasible points nearer a stop (marked *, each with its note)\n";
  const char* u_names[2] = {"u_egr", "u_vgt"};
  const char* r_names[2] = {"p_im", "x_egr"};
  out << "largest neighbour jumps:";
  for (int k = 0; k < 2; ++k)
    out << " " << u_names[k] << " " << std::setprecision(1) << c.u_ss[k].size << " % ("
        << point_label(g, c.u_ss[k].from) << " - " << point_label(g, c.u_ss[k].to) << ");";
  for (int k = 0; k < 2; ++k)
    out << " " << r_names[k] << " " << std::setprecision(3) << c.r[k].size << " ("
        << point_label(g, c.r[k].from) << " - " << point_label(g, c.r[k].to) << ")"
        << (k ? "\n" : ";");
}

nlohmann::json jump_json(const grids::NeighbourJump& j) {
  const auto index = [](int k) { return k >= 0 ? nlohmann::json(k) : nlohmann::json(nullptr); };
  return {{"size", j.size}, {"from", index(j.from)}, {"to", index(j.to)}};
}

nlohmann::json calibration_json(const grids::CalibrationSummary& c) {
  return {{"margin_pct", {c.margin_pct(0), c.margin_pct(1)}},
          {"min_margin_pct", {c.min_margin(0), c.min_margin(1)}},
          {"points_below_margin", c.below_margin},
          {"max_jump_u_ss", {{"u_egr", jump_json(c.u_ss[0])}, {"u_vgt", jump_json(c.u_ss[1])}}},
          {"max_jump_r", {{"p_im", jump_json(c.r[0])}, {"x_egr", jump_json(c.r[1])}}}};
}

void run_build(const std::string& output, const std::string& engine_file,
               const std::string& config_file, unsigned threads, bool quiet, const Output& out) {
  const grids::GridConfig config =
      grids::load_grid_config(config_file.empty() ? default_config() : fs::path(config_file));
  const fs::path engine_path = engine_file.empty() ? fs::path() : fs::path(engine_file);
  const auto plant = engine::EnginePlant::from_file(engine_path);
  const grids::SteadyFactory steady = [&engine_path]() -> std::unique_ptr<grids::SteadyStateModel> {
    return engine::EngineSteadyState::from_file(engine_path);
  };
  grids::BuildOptions options;
  options.threads = threads;
  options.quiet = quiet;
  options.engine = engine_file.empty() ? "shipped engine parameters" : engine_file;
  grids::BuildStats stats;
  const Grid grid = grids::build_grid(config, *plant, steady, options, &stats);
  grids::save_grid(grid, output);
  const auto summary = grids::summarize_fits(grid);
  auto& text = out.text();
  text << "wrote " << output << ": " << stats.feasible << " of 99 points feasible, built in "
       << std::fixed << std::setprecision(1) << stats.total_s << " s (calibration "
       << stats.calibration_s << " s, " << stats.steady_evaluations
       << " steady states; identification " << stats.identification_s << " s) on "
       << (threads ? threads : default_threads()) << " threads\n";
  const auto cal = grids::summarize_calibration(grid);
  print_calibration(text, grid, cal);
  print_summary(text, grid, summary);
  out.emit({{"output", output},
            {"build_seconds", stats.total_s},
            {"calibration_seconds", stats.calibration_s},
            {"identification_seconds", stats.identification_s},
            {"steady_state_evaluations", stats.steady_evaluations},
            {"summary", summary_json(grid, summary)},
            {"calibration", calibration_json(cal)}});
}

void run_show(const std::string& path, const Output& out) {
  const Grid g = grids::load_grid(path);
  const auto s = grids::summarize_fits(g);
  auto& text = out.text();
  text << path << ": empc grid version " << g.version << ", " << g.n_e_rpm.size() << " speeds x "
       << g.fuel_mg.size() << " fuel values, dt " << g.dt_s << " s; limits C x <= d:";
  for (const auto& n : g.limit_names) text << " " << n;
  text << "\n";
  print_table(text, g);
  const auto cal = grids::summarize_calibration(g);
  print_calibration(text, g, cal);
  print_summary(text, g, s);
  for (const auto& w : g.warnings) text << "warning: " << w << "\n";
  for (const auto& p : g.points)
    for (const auto& w : p.warnings)
      if (p.feasible) text << "warning: point (" << p.i << ", " << p.j << "): " << w << "\n";
  if (!out.json()) return;
  nlohmann::json points = nlohmann::json::array();
  for (const GridPoint& p : g.points) {
    nlohmann::json regions = nlohmann::json::array();
    for (const auto& v : p.tuning) regions.push_back(v.region);
    points.push_back({{"n_e_rpm", p.n_e_rpm},
                      {"fuel_mg", p.fuel_mg},
                      {"feasible", p.feasible},
                      {"carried_from", p.carried_from >= 0 ? nlohmann::json(p.carried_from)
                                                           : nlohmann::json(nullptr)},
                      {"fit_free_p_im", nullable(p.fit_free_p_im)},
                      {"fit_free_x_egr", nullable(p.fit_free_x_egr)},
                      {"fit_onestep_p_im", nullable(p.fit_onestep_p_im)},
                      {"fit_onestep_x_egr", nullable(p.fit_onestep_x_egr)},
                      {"spectral_radius", p.spectral_radius},
                      {"x_ss", {p.x_ss(0), p.x_ss(1)}},
                      {"u_ss", {p.u_ss(0), p.u_ss(1)}},
                      {"margin_pct", {grids::point_margin(p)(0), grids::point_margin(p)(1)}},
                      {"below_margin", p.feasible && grids::below_margin(g, p)},
                      {"calibration_note", p.calibration_note},
                      {"lambda_ss", p.lambda_ss},
                      {"C", empc::to_json(p.C)},
                      {"d", empc::to_json_vector(p.d)},
                      {"tuning_regions", regions},
                      {"warnings", p.warnings}});
  }
  out.emit({{"file", path},
            {"version", g.version},
            {"limit_names", g.limit_names},
            {"points", points},
            {"summary", summary_json(g, s)},
            {"calibration", calibration_json(cal)},
            {"warnings", g.warnings}});
}

// A heat map over (speed, fuel) of one per-point value; infeasible points are blank.
plot::Heatmap map_of(const Grid& g, const std::string& title, const std::string& unit,
                     double (*value)(const GridPoint&)) {
  plot::Heatmap m;
  m.title = title;
  m.xlabel = "engine speed [rpm]";
  m.ylabel = "fuel [mg/cycle/cyl]";
  m.zlabel = unit;
  m.x = g.n_e_rpm;
  m.y = g.fuel_mg;
  for (std::size_t j = 0; j < g.fuel_mg.size(); ++j)
    for (std::size_t i = 0; i < g.n_e_rpm.size(); ++i) {
      const GridPoint& p = g.at(static_cast<int>(i), static_cast<int>(j));
      m.z.push_back(p.feasible ? value(p) : std::nan(""));
    }
  return m;
}

void run_plot(const std::string& path, const std::string& dir, const Output& out) {
  const Grid g = grids::load_grid(path);
  const fs::path d(dir);
  const std::string blank = " (blank: infeasible)";
  plot::heatmaps(d / "setpoints.png", "set-points r = x_ss" + blank,
                 {map_of(g, "p_im set-point", "bar", [](const GridPoint& p) { return p.x_ss(0); }),
                  map_of(g, "x_egr set-point", "-", [](const GridPoint& p) { return p.x_ss(1); })});
  plot::heatmaps(d / "feedforward.png", "look-up feedforward u_ss" + blank,
                 {map_of(g, "u_egr", "% open", [](const GridPoint& p) { return p.u_ss(0); }),
                  map_of(g, "u_vgt", "% open", [](const GridPoint& p) { return p.u_ss(1); })});
  plot::heatmaps(
      d / "fit.png", "identification fit on held-out data" + blank,
      {map_of(g, "free-run fit p_im", "%", [](const GridPoint& p) { return p.fit_free_p_im; }),
       map_of(g, "free-run fit x_egr", "%", [](const GridPoint& p) { return p.fit_free_x_egr; }),
       map_of(g, "one-step fit p_im", "%", [](const GridPoint& p) { return p.fit_onestep_p_im; }),
       map_of(g, "one-step fit x_egr", "%",
              [](const GridPoint& p) { return p.fit_onestep_x_egr; })});
  plot::heatmaps(
      d / "engine.png", "steady state at the set-point" + blank,
      {map_of(g, "lambda_O", "-", [](const GridPoint& p) { return p.lambda_ss; }),
       map_of(g, "p_em", "bar", [](const GridPoint& p) { return p.p_em_ss_bar; }),
       map_of(g, "spectral radius of A", "-", [](const GridPoint& p) { return p.spectral_radius; }),
       map_of(g, "omega_t", "rad/s", [](const GridPoint& p) { return p.omega_t_ss_rad_s; })});
  const std::vector<std::string> files{"setpoints.png", "feedforward.png", "fit.png", "engine.png"};
  for (const auto& f : files) out.text() << "wrote " << (d / f).string() << "\n";
  out.emit({{"files", files}, {"dir", dir}});
}

}  // namespace

void register_grid(CLI::App& app) {
  CLI::App* grid = app.add_subcommand(
      "grid", "The operating grid: calibration, LPV identification, limits and tuning regions");
  grid->require_subcommand(1);

  {
    CLI::App* build = grid->add_subcommand(
        "build", "Calibrate, identify and validate the 9 x 11 grid from the engine model");
    auto output = std::make_shared<std::string>("grid.json");
    auto engine_file = std::make_shared<std::string>();
    auto config_file = std::make_shared<std::string>();
    auto threads = std::make_shared<unsigned>(0);
    auto quiet = std::make_shared<bool>(false);
    auto json = std::make_shared<bool>(false);
    build->add_option("-o,--output", *output, "grid file to write")->capture_default_str();
    build->add_option("--engine", *engine_file, "engine parameter file (default: the shipped one)")
        ->check(CLI::ExistingFile);
    build
        ->add_option("--config", *config_file,
                     "grid config (default: data/config/grid.json of the source tree)")
        ->check(CLI::ExistingFile);
    build->add_option("--threads", *threads, "worker threads (default: all cores)");
    build->add_flag("--quiet", *quiet, "no progress lines");
    build->add_flag("--json", *json, "print a JSON report on stdout");
    build->callback(
        [=] { run_build(*output, *engine_file, *config_file, *threads, *quiet, Output(*json)); });
  }
  {
    CLI::App* show = grid->add_subcommand("show", "The fit table, limits and flags of a grid file");
    auto path = std::make_shared<std::string>();
    auto json = std::make_shared<bool>(false);
    show->add_option("grid", *path, "grid file")->required()->check(CLI::ExistingFile);
    show->add_flag("--json", *json, "print a JSON object on stdout");
    show->callback([=] { run_show(*path, Output(*json)); });
  }
  {
    CLI::App* plotc =
        grid->add_subcommand("plot", "PNG heat maps of set-points, feedforward and fits");
    auto path = std::make_shared<std::string>();
    auto dir = std::make_shared<std::string>();
    auto json = std::make_shared<bool>(false);
    plotc->add_option("grid", *path, "grid file")->required()->check(CLI::ExistingFile);
    plotc->add_option("-o,--output", *dir, "folder for the PNGs")->required();
    plotc->add_flag("--json", *json, "print a JSON object on stdout");
    plotc->callback([=] { run_plot(*path, *dir, Output(*json)); });
  }
}

}  // namespace empc::cli
