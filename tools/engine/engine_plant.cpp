#include "tools/engine/engine_plant.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "common/error.hpp"
#include "tools/engine/engine_steady.hpp"
#include "tools/engine/tolerances.hpp"

namespace empc::engine {

namespace {

// Breakpoints closer than this to a piece's ends are the same instant (time sums in floating
// point drift by far less).
constexpr double kTimeEps = kRoundoffSlack;

void check_finite(double v, const char* name) {
  if (!std::isfinite(v))
    throw InputError(std::string("engine plant: input '") + name + "': expected a finite number");
}

}  // namespace

grids::PlantOutputs to_outputs(const Signals& s) {
  grids::PlantOutputs y;
  y.p_im_Pa = s.p_im;
  y.x_egr = s.x_egr;
  y.p_em_Pa = s.p_em;
  y.W_c_kg_s = s.W_c;
  y.W_egr_kg_s = s.W_egr;
  y.lambda_O = s.lambda_O;
  y.omega_t_rad_s = s.omega_t;
  y.M_e_Nm = s.M_e;
  return y;
}

EnginePlant::EnginePlant(EngineParameters p, PlantOptions options)
    : model_(std::move(p)), integrator_(options.integrator) {
  history_.reserve(64);
  breaks_.reserve(16);
  reset_to_state(model_.initial_state({}), grids::PlantInputs{});
}

std::unique_ptr<EnginePlant> EnginePlant::from_file(const std::filesystem::path& path) {
  return std::make_unique<EnginePlant>(
      load_engine_parameters(path.empty() ? default_engine_parameter_path() : path));
}

grids::PlantInputs EnginePlant::clamp_inputs(const grids::PlantInputs& u, bool* clamped) const {
  return clamp_plant_inputs(model_.parameters().ranges, u, clamped);
}

grids::PlantInputs clamp_plant_inputs(const InputRanges& r, const grids::PlantInputs& u,
                                      bool* clamped) {
  check_finite(u.n_e_rpm, "n_e_rpm");
  check_finite(u.u_delta_mg, "u_delta_mg");
  check_finite(u.u_egr_pct, "u_egr_pct");
  check_finite(u.u_vgt_pct, "u_vgt_pct");
  grids::PlantInputs c;
  c.n_e_rpm = std::clamp(u.n_e_rpm, r.n_e_min, r.n_e_max);
  c.u_delta_mg = std::clamp(u.u_delta_mg, 0.0, r.u_delta_max);
  c.u_egr_pct = std::clamp(u.u_egr_pct, r.u_egr_min, r.u_egr_max);
  c.u_vgt_pct = std::clamp(u.u_vgt_pct, r.u_vgt_min, r.u_vgt_max);
  if (clamped)
    *clamped = c.n_e_rpm != u.n_e_rpm || c.u_delta_mg != u.u_delta_mg ||
               c.u_egr_pct != u.u_egr_pct || c.u_vgt_pct != u.u_vgt_pct;
  return c;
}

void EnginePlant::reset_to_state(const State& x, const grids::PlantInputs& u) {
  last_ = clamp_inputs(u, &clamped_);
  x_ = x;
  model_.clamp_state(x_);
  t_ = 0;
  history_.clear();
  history_.push_back({-std::numeric_limits<double>::infinity(), last_.u_egr_pct, last_.u_vgt_pct});
}

void EnginePlant::reset(const grids::PlantInputs& u) {
  const grids::PlantInputs c = clamp_inputs(u);
  const EngineSteadyState steady(model_.parameters());
  const SteadyResult r = steady.solve(c);
  // Without a converged equilibrium, the solver's best point (after its simulation fallback) is
  // the closest the model reaches.
  reset_to_state(r.x, c);
}

const EnginePlant::Command& EnginePlant::command_at(double s, double tau) const {
  // The last command that started at or before s - tau (history is sorted by start time).
  const double when = s - tau;
  for (std::size_t i = history_.size(); i-- > 1;)
    if (history_[i].t_start <= when + kTimeEps) return history_[i];
  return history_.front();
}

ModelInputs EnginePlant::delayed_inputs(double s, const grids::PlantInputs& u) const {
  const EngineParameters& p = model_.parameters();
  ModelInputs m;
  m.n_e_rpm = u.n_e_rpm;
  m.u_delta_mg = u.u_delta_mg;
  m.u_egr_pct = command_at(s, p.tau_degr).u_egr;
  m.u_vgt_pct = command_at(s, p.tau_dvgt).u_vgt;
  return m;
}

grids::PlantOutputs EnginePlant::step(const grids::PlantInputs& u_in, double dt_s) {
  if (!(dt_s > 0) || !std::isfinite(dt_s))
    throw InputError("engine plant: step: expected a positive finite sample time");
  const grids::PlantInputs u = clamp_inputs(u_in, &clamped_);
  last_ = u;
  const EngineParameters& p = model_.parameters();
  history_.push_back({t_, u.u_egr_pct, u.u_vgt_pct});

  // Breakpoints inside (t, t + dt): command starts shifted by either dead time.
  const double t0 = t_, t1 = t_ + dt_s;
  breaks_.clear();
  for (const Command& c : history_)
    for (double tau : {p.tau_degr, p.tau_dvgt}) {
      const double b = c.t_start + tau;
      if (b > t0 + kTimeEps && b < t1 - kTimeEps) breaks_.push_back(b);
    }
  std::sort(breaks_.begin(), breaks_.end());
  breaks_.push_back(t1);

  // Integrate piece by piece; the delayed commands are constant on each piece (read at its
  // midpoint). Neighbouring pieces with equal commands are one piece: the breakpoint between
  // them is no discontinuity, and one piece saves the integrator a restart.
  double a = t0;
  for (std::size_t i = 0; i < breaks_.size(); ++i) {
    const double b = breaks_[i];
    if (b - a <= kTimeEps) continue;
    const ModelInputs m = delayed_inputs(0.5 * (a + b), u);
    double end = b;
    for (; i + 1 < breaks_.size(); ++i) {
      const double c = breaks_[i + 1];
      if (c - end <= kTimeEps) continue;
      const ModelInputs next = delayed_inputs(0.5 * (end + c), u);
      if (next.u_egr_pct != m.u_egr_pct || next.u_vgt_pct != m.u_vgt_pct) break;
      end = c;
    }
    integrator_.integrate(model_, m, x_, a, end);
    a = end;
  }
  t_ = t1;

  // Forget commands no dead time can reach any more (keep the one active at t - max tau).
  const double horizon = t_ - std::max(p.tau_degr, p.tau_dvgt) - kTimeEps;
  std::size_t keep = 0;
  for (std::size_t i = 0; i < history_.size(); ++i)
    if (history_[i].t_start <= horizon) keep = i;
  if (keep > 0) history_.erase(history_.begin(), history_.begin() + static_cast<long>(keep));
  return outputs();
}

Signals EnginePlant::signals() const {
  return model_.signals(x_, delayed_inputs(t_, last_));
}

grids::PlantOutputs EnginePlant::outputs() const {
  return to_outputs(signals());
}

std::unique_ptr<grids::Plant> EnginePlant::clone() const {
  return std::make_unique<EnginePlant>(*this);
}

}  // namespace empc::engine
