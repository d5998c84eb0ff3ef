#include "tools/engine/engine_steady.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

#include "tools/engine/engine_integrator.hpp"
#include "tools/engine/engine_plant.hpp"

namespace empc::engine {

namespace {

constexpr int kN = 5;  // unknowns: p_im, p_em, X_Oim, X_Oem, omega_t
using Vec = Eigen::Matrix<double, kN, 1>;
using Mat = Eigen::Matrix<double, kN, kN>;

// Newton stops at this residual; the acceptance test below (1e-9) leaves margin for it.
constexpr double kNewtonTol = 1e-12;
constexpr double kAcceptTol = 1e-9;
// Forward-difference step of Newton's Jacobian, relative to each unknown (at least 1): above
// sqrt(machine epsilon) (1.5e-8), so the residual's own noise (its fixed point stops at 1e-11,
// engine_model.cpp) stays well below the difference it divides.
constexpr double kJacobianStep = 1e-7;
// Sufficient decrease of the backtracking line search (Armijo's condition on the residual's
// norm; 1e-4 is the customary choice, Nocedal and Wright, Numerical Optimization, Sec. 3.1).
constexpr double kSufficientDecrease = 1e-4;

struct Problem {
  const EngineModel& model;
  ModelInputs u;
  Vec scale;

  State state(const Vec& z) const {
    State x{};
    for (int i = 0; i < kN; ++i) x[i] = z(i) * scale(i);
    x[kUegr1] = x[kUegr2] = u.u_egr_pct;
    x[kUvgt] = u.u_vgt_pct;
    return x;
  }
  Vec unknowns(const State& x) const {
    Vec z;
    for (int i = 0; i < kN; ++i) z(i) = x[i] / scale(i);
    return z;
  }
  // Keeps the iterate where the model is defined and unclamped.
  void project(Vec& z) const {
    const EngineParameters& p = model.parameters();
    const ModelLimits& l = model.limits();
    z(0) =
        std::clamp(z(0), l.p_im_min_rel * p.p_amb / scale(0), l.p_im_max_rel * p.p_amb / scale(0));
    z(1) = std::clamp(z(1), 1.0001 * p.p_amb / scale(1), 1e3);
    z(2) = std::clamp(z(2), 0.0, p.X_Oc / scale(2));
    z(3) = std::clamp(z(3), 0.0, p.X_Oc / scale(3));
    z(4) = std::clamp(z(4), l.omega_t_min / scale(4), 1e3);
  }
  // The five balances, each made dimensionless by the size of its terms.
  Vec residual(const Vec& z, Signals* out = nullptr) const {
    const State x = state(z);
    State d;
    Signals s;
    model.evaluate(x, u, d, s);
    const double X_Oc = model.parameters().X_Oc;
    Vec r;
    r(0) = (s.W_c + s.W_egr - s.W_ei) / s.W_ei;
    r(1) = (s.W_eo - s.W_t - s.W_egr) / s.W_eo;
    r(2) = ((s.X_Oem - s.X_Oim) * s.W_egr + (X_Oc - s.X_Oim) * s.W_c) / (s.W_ei * X_Oc);
    r(3) = (s.X_Oe - s.X_Oem) / X_Oc;
    r(4) = (s.P_t_eta_m - s.P_c) / std::max({s.P_c, s.P_t_eta_m, 1.0});
    if (out) *out = s;
    return r;
  }
};

// Damped Newton from z; returns true when the residual reaches kNewtonTol.
bool newton(const Problem& pr, Vec& z, int& iterations, int max_iter = 60) {
  pr.project(z);
  Vec r = pr.residual(z);
  double norm = r.lpNorm<Eigen::Infinity>();
  for (int it = 0; it < max_iter; ++it) {
    if (!std::isfinite(norm)) return false;
    if (norm <= kNewtonTol) return true;
    ++iterations;
    Mat J;
    for (int j = 0; j < kN; ++j) {
      Vec zp = z;
      const double h = kJacobianStep * std::max(1.0, std::abs(z(j)));
      zp(j) += h;
      J.col(j) = (pr.residual(zp) - r) / h;
    }
    const Vec dz = J.fullPivLu().solve(-r);
    if (!dz.allFinite()) return false;
    // Limit the step to 30 % of each unknown's scale, then backtrack on the residual norm.
    double alpha = 1;
    for (int i = 0; i < kN; ++i)
      if (std::abs(dz(i)) > 0.3) alpha = std::min(alpha, 0.3 / std::abs(dz(i)));
    bool improved = false;
    for (int k = 0; k < 30; ++k, alpha *= 0.5) {
      Vec zn = z + alpha * dz;
      pr.project(zn);
      const Vec rn = pr.residual(zn);
      const double nn = rn.lpNorm<Eigen::Infinity>();
      if (std::isfinite(nn) && nn < (1 - kSufficientDecrease * alpha) * norm) {
        z = zn;
        r = rn;
        norm = nn;
        improved = true;
        break;
      }
    }
    if (!improved) return norm <= kNewtonTol;
  }
  return norm <= kNewtonTol;
}

}  // namespace

EngineSteadyState::EngineSteadyState(EngineParameters p) : model_(std::move(p)) {}

std::unique_ptr<EngineSteadyState> EngineSteadyState::from_file(const std::filesystem::path& path) {
  return std::make_unique<EngineSteadyState>(
      load_engine_parameters(path.empty() ? default_engine_parameter_path() : path));
}

SteadyResult EngineSteadyState::solve(const grids::PlantInputs& u_in,
                                      const std::optional<State>& guess) const {
  // The same clamp the plant applies.
  // A private copy of the model: its RHS counter is the only mutable state, and steady() may be
  // called from several threads at once (grids builds its tables in parallel).
  const EngineModel model = model_;
  const EngineParameters& p = model.parameters();
  const grids::PlantInputs c = clamp_plant_inputs(p.ranges, u_in);
  ModelInputs u{c.n_e_rpm, c.u_delta_mg, c.u_egr_pct, c.u_vgt_pct};
  Vec scale;
  scale << p.p_amb, p.p_amb, p.X_Oc, p.X_Oc, 1e4;
  const Problem pr{model, u, scale};

  SteadyResult res;
  State x0 = guess ? *guess : model.initial_state(u);
  x0[kUegr1] = x0[kUegr2] = u.u_egr_pct;
  x0[kUvgt] = u.u_vgt_pct;
  Vec z = pr.unknowns(x0);
  bool ok = newton(pr, z, res.newton_iterations);

  // Simulation fallback: let the model settle a while, then polish with Newton again.
  Integrator integ;
  State xs = x0;
  const double chunk = 2.0, limit = 60.0;
  while (!ok && res.simulated_seconds < limit) {
    integ.integrate(model, u, xs, 0, chunk);
    res.simulated_seconds += chunk;
    z = pr.unknowns(xs);
    ok = newton(pr, z, res.newton_iterations, 30);
  }
  if (!ok && res.simulated_seconds >= limit) z = pr.unknowns(xs);

  Signals s;
  const Vec r = pr.residual(z, &s);
  res.x = pr.state(z);
  res.s = s;
  res.max_residual = r.lpNorm<Eigen::Infinity>();
  res.mass_balance_intake = std::abs(s.W_c + s.W_egr - s.W_ei) / s.W_ei;
  res.mass_balance_exhaust = std::abs(s.W_eo - s.W_t - s.W_egr) / s.W_eo;
  res.converged = res.max_residual <= kAcceptTol && res.mass_balance_intake <= kAcceptTol &&
                  res.mass_balance_exhaust <= kAcceptTol;
  return res;
}

grids::SteadyState EngineSteadyState::steady(const grids::PlantInputs& u) const {
  const SteadyResult r = solve(u);
  grids::SteadyState out;
  out.converged = r.converged;
  out.y = to_outputs(r.s);
  return out;
}

}  // namespace empc::engine
