#include "tools/sim/scenario.hpp"

#include <algorithm>
#include <cmath>

#include "common/error.hpp"
#include "tools/engine/whtc.hpp"
#include "tools/sim/full_load_holds.hpp"
#include "tools/sim/random_drive.hpp"
#include "tools/sim/setpoint_steps.hpp"

namespace empc::sim {

namespace {

// A piecewise-linear profile through (t, v) knots, sampled at k dt.
std::vector<double> profile(const std::vector<std::pair<double, double>>& knots, double duration,
                            double dt) {
  const auto n = static_cast<std::size_t>(std::llround(duration / dt));
  std::vector<double> v(n);
  for (std::size_t k = 0; k < n; ++k) {
    const double t = dt * static_cast<double>(k);
    std::size_t i = 0;
    while (i + 1 < knots.size() && knots[i + 1].first <= t) ++i;
    if (i + 1 >= knots.size()) {
      v[k] = knots.back().second;
      continue;
    }
    const auto [t0, v0] = knots[i];
    const auto [t1, v1] = knots[i + 1];
    v[k] = t1 > t0 ? v0 + (v1 - v0) * (t - t0) / (t1 - t0) : v1;
  }
  return v;
}

// A step as two knots 40 ms apart (one sample of ramp, as a pedal tip-in is not instantaneous).
void step_to(std::vector<std::pair<double, double>>& k, double t, double v) {
  k.emplace_back(t, k.back().second);
  k.emplace_back(t + 0.04, v);
}

}  // namespace

const std::vector<std::string>& scenario_names() {
  static const std::vector<std::string> names = {"steps",  "mismatch",  "whtc",    "idle",
                                                 "random", "setpoints", "fullload"};
  return names;
}

Scenario make_scenario(const std::string& name, const engine::EngineParameters& params,
                       const std::filesystem::path& cycle_csv, double dt, const std::string& where,
                       const ScenarioContext& context) {
  Scenario s;
  s.name = name;
  s.dt_s = dt;
  if (name == "steps") {
    std::vector<std::pair<double, double>> fuel = {{0, 60}};
    step_to(fuel, 5, 130);
    step_to(fuel, 15, 60);
    const std::vector<std::pair<double, double>> speed = {
        {0, 1500}, {25, 1500}, {28, 1900}, {35, 1900}, {38, 1500}};
    s.n_e_rpm = profile(speed, 45, dt);
    s.fuel_mg = profile(fuel, 45, dt);
  } else if (name == "mismatch") {
    std::vector<std::pair<double, double>> fuel = {{0, 60}};
    step_to(fuel, 5, 110);
    step_to(fuel, 18, 60);
    s.n_e_rpm = profile({{0, 1500}}, 30, dt);
    s.fuel_mg = profile(fuel, 30, dt);
    s.hold_setpoint = true;
  } else if (name == "idle") {
    // every 4 s: a 0.5 s speed ramp, and 2 s later a fuel step, alternating up and down
    std::vector<std::pair<double, double>> speed = {{0, 600}}, fuel = {{0, 15}};
    for (int c = 0; c < 10; ++c) {
      const double t = 2 + 4.0 * c;
      const bool up = c % 2 == 0;
      speed.emplace_back(t, up ? 600 : 900);
      speed.emplace_back(t + 0.5, up ? 900 : 600);
      step_to(fuel, t + 2, up ? 60 : 15);
    }
    s.n_e_rpm = profile(speed, 42, dt);
    s.fuel_mg = profile(fuel, 42, dt);
  } else if (name == "random") {
    if (context.grid == nullptr) throw InputError(where + ": 'random' needs the grid");
    s = random_drive(*context.grid, context.seed, context.random_seconds, dt);
  } else if (name == "setpoints") {
    if (context.grid == nullptr) throw InputError(where + ": 'setpoints' needs the grid");
    s = setpoint_steps(*context.grid, dt);
  } else if (name == "fullload") {
    if (context.grid == nullptr) throw InputError(where + ": 'fullload' needs the grid");
    s = full_load_holds(*context.grid, dt);
  } else if (name == "whtc") {
    const engine::DriveCycle c = engine::make_whtc(params, cycle_csv, 600, dt);
    s.n_e_rpm = c.n_e_rpm;
    s.fuel_mg = c.u_delta_mg;
    s.plot_seconds = 600;
  } else {
    std::string list;
    for (const std::string& n : scenario_names()) list += (list.empty() ? "" : ", ") + n;
    throw InputError(where + ": expected one of " + list + ", got '" + name + "'");
  }
  return s;
}

Scenario node_scenario(double n_e_rpm, double fuel_mg, double seconds,
                       const std::vector<Eigen::Vector2d>& offsets, double dt) {
  Scenario s;
  s.name = "node";
  s.dt_s = dt;
  const auto n = static_cast<std::size_t>(std::llround(seconds / dt));
  s.n_e_rpm.assign(n, n_e_rpm);
  s.fuel_mg.assign(n, fuel_mg);
  s.r_offset.assign(n, Eigen::Vector2d::Zero());
  const std::size_t parts = offsets.size() + 1;
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t part = k * parts / n;
    if (part > 0) s.r_offset[k] = offsets[part - 1];
  }
  return s;
}

}  // namespace empc::sim
