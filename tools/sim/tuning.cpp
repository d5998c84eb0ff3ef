#include "tools/sim/tuning.hpp"

#include <cmath>
#include <cstdio>
#include <nlopt.hpp>
#include <set>
#include <sstream>

#include "common/atomic_file.hpp"
#include "common/error.hpp"
#include "common/json_read.hpp"
#include "common/progress.hpp"
#include "grids/bilinear.hpp"
#include "tools/engine/engine_plant.hpp"
#include "tools/sim/closed_loop.hpp"
#include "tools/sim/metrics.hpp"
#include "tools/sim/scenario.hpp"

namespace empc::sim {

namespace {

struct Evaluation {
  double e_p = 0, e_x = 0, travel = 0;
  bool failed = false;
};

Evaluation evaluate(const grids::Grid& grid, const engine::EngineParameters& params,
                    const Scenario& sc, Scheme scheme) {
  Evaluation e;
  try {
    const OnlineGrid g = build_online_grid(grid);
    auto ctrl = make_online_controller(g, Impl::Online);
    engine::EnginePlant plant(params);
    const Trace t = run_closed_loop(grid, plant, *ctrl, scheme, sc);
    const RunMetrics m = run_metrics(t, EngineLimits{}, sc.dt_s);
    e.e_p = m.e_p_im_bar;
    e.e_x = m.e_x_egr;
    e.travel = m.travel_egr_pct + m.travel_vgt_pct;
    e.failed = m.qp_failed > 0 || !std::isfinite(e.e_p + e.e_x + e.travel);
  } catch (const InputError&) {
    e.failed = true;  // weights the formulation rejects (no stabilizing DARE, ...)
  }
  return e;
}

// Regions with a node that has weight > 0 somewhere along the scenario.
std::set<int> visited_regions(const grids::Grid& grid, const Scenario& sc) {
  std::set<int> regions;
  for (std::size_t k = 0; k < sc.size(); ++k) {
    const grids::BilinearCell c =
        grids::bilinear_cell(grid.n_e_rpm, grid.fuel_mg, sc.n_e_rpm[k], sc.fuel_mg[k]);
    const int corners[4][2] = {{c.i, c.j}, {c.i + 1, c.j}, {c.i, c.j + 1}, {c.i + 1, c.j + 1}};
    for (int n = 0; n < 4; ++n)
      if (c.w[static_cast<std::size_t>(n)] > 0)
        for (const grids::TuningVariant& v : grid.at(corners[n][0], corners[n][1]).tuning)
          regions.insert(v.region);
  }
  return regions;
}

grids::TuningWeights scaled(const grids::TuningWeights& w, const std::vector<double>& x) {
  grids::TuningWeights s = w;
  // D Q D with D = diag(sqrt(10^x)): keeps Q symmetric and definite
  const Eigen::Vector2d dq(std::pow(10.0, x[0] / 2), std::pow(10.0, x[1] / 2));
  const Eigen::Vector2d dr(std::pow(10.0, x[2] / 2), std::pow(10.0, x[3] / 2));
  s.Q_e = dq.asDiagonal() * w.Q_e * dq.asDiagonal();
  s.R = dr.asDiagonal() * w.R * dr.asDiagonal();
  return s;
}

std::string matrix_text(const Eigen::Matrix2d& m) {
  char b[128];
  std::snprintf(b, sizeof b, "[[%.4g, %.4g], [%.4g, %.4g]]", m(0, 0), m(0, 1), m(1, 0), m(1, 1));
  return b;
}

nlohmann::json matrix_json(const Eigen::Matrix2d& m) {
  return nlohmann::json::array({{m(0, 0), m(0, 1)}, {m(1, 0), m(1, 1)}});
}

}  // namespace

TuningResult tune_regions(const grids::Grid& grid, const engine::EngineParameters& params,
                          const TuningOptions& o) {
  const Scenario sc = make_scenario(o.scenario, params, {}, grid.dt_s);
  TuningResult r;
  r.tuned = grid;
  const Evaluation e0 = evaluate(grid, params, sc, o.scheme);
  if (e0.failed || !(e0.e_p > 0 && e0.e_x > 0 && e0.travel > 0))
    throw InputError("tuning: the hand-set weights' run on '" + o.scenario +
                     "' failed or has no error to reduce");
  auto cost = [&](const Evaluation& e) {
    if (e.failed) return 1e6;
    return e.e_p / e0.e_p + e.e_x / e0.e_x + o.travel_weight * e.travel / e0.travel;
  };
  r.cost_default = cost(e0);
  r.e_p_im_default = e0.e_p;
  r.e_x_egr_default = e0.e_x;
  const std::set<int> visited = visited_regions(grid, sc);
  Progress progress("tuning on " + o.scenario, static_cast<long>(visited.size()) * o.max_evals,
                    "runs", o.quiet);
  double current = r.cost_default;
  for (std::size_t reg = 0; reg < grid.regions.size(); ++reg) {
    RegionTuning t;
    t.region = static_cast<int>(reg);
    t.name = grid.regions[reg].name;
    t.before = t.after = r.tuned.regions[reg].weights;
    t.visited = visited.count(t.region) > 0;
    t.cost_before = t.cost_after = current;
    if (t.visited) {
      grids::Grid trial = r.tuned;
      auto objective = [&](const std::vector<double>& x) {
        trial.regions[reg].weights = scaled(t.before, x);
        ++t.evals;
        const double j = cost(evaluate(trial, params, sc, o.scheme));
        progress.tick();
        return j;
      };
      nlopt::opt opt(nlopt::LN_SBPLX, 4);
      opt.set_lower_bounds(std::vector<double>(4, -o.log10_range));
      opt.set_upper_bounds(std::vector<double>(4, o.log10_range));
      opt.set_maxeval(o.max_evals);
      opt.set_xtol_abs(0.02);
      opt.set_initial_step(std::vector<double>(4, 0.5));
      using Obj = decltype(objective);
      opt.set_min_objective([](const std::vector<double>& x, std::vector<double>&,
                               void* data) { return (*static_cast<Obj*>(data))(x); },
                            &objective);
      std::vector<double> x(4, 0.0);
      double best = current;
      try {
        opt.optimize(x, best);
      } catch (const nlopt::roundoff_limited&) {
        // the best point so far is in x
      }
      if (best < current) {
        t.after = scaled(t.before, x);
        r.tuned.regions[reg].weights = t.after;
        current = best;
      }
      t.cost_after = current;
    }
    r.regions.push_back(t);
  }
  progress.finish();
  const Evaluation e1 = evaluate(r.tuned, params, sc, o.scheme);
  r.cost_tuned = cost(e1);
  r.e_p_im_tuned = e1.e_p;
  r.e_x_egr_tuned = e1.e_x;
  return r;
}

nlohmann::json TuningResult::to_json() const {
  nlohmann::json regs = nlohmann::json::array();
  for (const RegionTuning& t : regions)
    regs.push_back({{"region", t.region},
                    {"name", t.name},
                    {"visited", t.visited},
                    {"evals", t.evals},
                    {"cost_before", t.cost_before},
                    {"cost_after", t.cost_after},
                    {"Q_e_before", matrix_json(t.before.Q_e)},
                    {"R_before", matrix_json(t.before.R)},
                    {"Q_e_after", matrix_json(t.after.Q_e)},
                    {"R_after", matrix_json(t.after.R)}});
  return {{"regions", regs},
          {"cost_default", cost_default},
          {"cost_tuned", cost_tuned},
          {"e_p_im_bar_default", e_p_im_default},
          {"e_x_egr_default", e_x_egr_default},
          {"e_p_im_bar_tuned", e_p_im_tuned},
          {"e_x_egr_tuned", e_x_egr_tuned}};
}

std::string TuningResult::markdown() const {
  std::ostringstream o;
  o << "## Tuning of (Q_e, R) per region\n\n| region | visited | runs | J before | J after | "
       "Q_e | R |\n|---|---|---|---|---|---|---|\n";
  for (const RegionTuning& t : regions) {
    o << "| " << t.name << " | " << (t.visited ? "yes" : "no") << " | " << t.evals << " | "
      << t.cost_before << " | " << t.cost_after << " | "
      << (t.visited ? matrix_text(t.before.Q_e) + " -> " + matrix_text(t.after.Q_e) : "-") << " | "
      << (t.visited ? matrix_text(t.before.R) + " -> " + matrix_text(t.after.R) : "-") << " |\n";
  }
  o << "\nWhole scenario: J " << cost_default << " (hand-set) -> " << cost_tuned
    << " (tuned); mean |e_p_im| " << e_p_im_default << " -> " << e_p_im_tuned
    << " bar, mean |e_x_egr| " << e_x_egr_default << " -> " << e_x_egr_tuned << "\n";
  return o.str();
}

void write_tuned_config(const std::filesystem::path& in, const TuningResult& r,
                        const std::filesystem::path& out) {
  JsonReader reader = JsonReader::from_file(in);
  nlohmann::json doc = reader.doc();
  if (!doc.contains("tuning") || !doc["tuning"].contains("regions") ||
      !doc["tuning"]["regions"].is_array() ||
      doc["tuning"]["regions"].size() != r.tuned.regions.size())
    throw InputError(in.string() + ": key 'tuning.regions': expected the " +
                     std::to_string(r.tuned.regions.size()) + " regions of the tuned grid");
  for (std::size_t i = 0; i < r.tuned.regions.size(); ++i) {
    nlohmann::json& reg = doc["tuning"]["regions"][i];
    if (reg.value("name", std::string()) != r.tuned.regions[i].name)
      throw InputError(in.string() + ": key 'tuning.regions[" + std::to_string(i) +
                       "].name': expected '" + r.tuned.regions[i].name + "'");
    reg["Q_e"] = matrix_json(r.tuned.regions[i].weights.Q_e);
    reg["R"] = matrix_json(r.tuned.regions[i].weights.R);
  }
  write_file_atomic(out, doc.dump(2) + "\n");
}

}  // namespace empc::sim
