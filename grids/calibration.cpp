#include "grids/calibration.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <nlopt.hpp>
#include <vector>

namespace empc::grids {

namespace {

constexpr double kFeasTol = 1e-4;
constexpr int kConstraints = 6;

// One calibration problem: evaluates the steady state once per decision point and serves the
// objective and all constraints from that evaluation (COBYLA asks for them at the same point).
struct Problem {
  const SteadyStateModel* model = nullptr;
  double n_e = 0, fuel = 0;
  const CalibrationSettings* s = nullptr;
  int evals = 0;
  std::vector<double> last_v;
  SteadyState last;
  Eigen::VectorXd last_g;
  double last_f = 0;
  // Best feasible and least violating points seen in any start.
  bool have_feasible = false;
  double best_f = std::numeric_limits<double>::infinity();
  Eigen::Vector2d best_u{0, 0}, least_u{0, 0};
  SteadyState best_ss, least_ss;
  double least_violation = std::numeric_limits<double>::infinity();

  Eigen::Vector2d to_u(const double* v) const {
    return s->u_lo + (s->u_hi - s->u_lo).cwiseProduct(Eigen::Vector2d(v[0], v[1]));
  }

  void evaluate(const double* v) {
    if (last_v.size() == 2 && last_v[0] == v[0] && last_v[1] == v[1]) return;
    last_v.assign(v, v + 2);
    const Eigen::Vector2d u = to_u(v);
    PlantInputs in;
    in.n_e_rpm = n_e;
    in.u_delta_mg = fuel;
    in.u_egr_pct = u(0);
    in.u_vgt_pct = u(1);
    last = model->steady(in);
    ++evals;
    if (!last.converged) {
      // No equilibrium: push the search away with a large violation and a poor objective.
      last_g = Eigen::VectorXd::Constant(kConstraints, 1.0);
      last_f = 10.0;
    } else {
      last_g = calibration_constraints(last.y, u(0), *s);
      last_f = calibration_objective(last.y, u, *s);
    }
    const double viol = last.converged ? last_g.maxCoeff() : std::numeric_limits<double>::max();
    if (viol <= kFeasTol && last_f < best_f) {
      have_feasible = true;
      best_f = last_f;
      best_u = u;
      best_ss = last;
    }
    if (viol < least_violation) {
      least_violation = viol;
      least_u = u;
      least_ss = last;
    }
  }
};

double objective(unsigned, const double* v, double*, void* data) {
  auto* p = static_cast<Problem*>(data);
  p->evaluate(v);
  return p->last_f;
}

struct ConstraintRef {
  Problem* p;
  int k;
};

double constraint(unsigned, const double* v, double*, void* data) {
  auto* c = static_cast<ConstraintRef*>(data);
  c->p->evaluate(v);
  return c->p->last_g(c->k);
}

void run_start(Problem& p, const Eigen::Vector2d& u0) {
  const CalibrationSettings& s = *p.s;
  nlopt::opt opt(nlopt::LN_COBYLA, 2);
  opt.set_lower_bounds(std::vector<double>{0.0, 0.0});
  opt.set_upper_bounds(std::vector<double>{1.0, 1.0});
  opt.set_min_objective(objective, &p);
  std::vector<ConstraintRef> refs;
  // The EGR driving-pressure bound (the last) is given to COBYLA only when it is on: a constant
  // constraint still changes COBYLA's path, and with the bound off the calibration must be the
  // one it was without it.
  const int active = s.dp_egr_min_bar > 0 ? kConstraints : kConstraints - 1;
  refs.reserve(static_cast<std::size_t>(active));
  for (int k = 0; k < active; ++k) refs.push_back({&p, k});
  for (auto& r : refs) opt.add_inequality_constraint(constraint, &r, 1e-6);
  opt.set_maxeval(s.max_evals);
  opt.set_xtol_abs(1e-5);  // 1e-5 of the search box: about 1e-3 % of valve travel
  opt.set_initial_step(std::vector<double>{0.08, 0.08});
  Eigen::Vector2d v0 = (u0 - s.u_lo).cwiseQuotient(s.u_hi - s.u_lo);
  v0 = v0.cwiseMax(0.0).cwiseMin(1.0);
  std::vector<double> v{v0(0), v0(1)};
  double f = 0;
  try {
    opt.optimize(v, f);
  } catch (const std::exception&) {
    // COBYLA's roundoff/forced stops leave the best points recorded in the Problem; use them.
  }
}

}  // namespace

double calibration_objective(const PlantOutputs& y, const Eigen::Vector2d& u,
                             const CalibrationSettings& s) {
  return -y.x_egr + s.pump_weight * (y.p_em_Pa - y.p_im_Pa) / 1e5 + s.valve_weight * u(0) / 100.0;
}

Eigen::VectorXd calibration_constraints(const PlantOutputs& y, double u_egr_pct,
                                        const CalibrationSettings& s) {
  Eigen::VectorXd g(kConstraints);
  g(0) = (s.lambda_target - y.lambda_O) / s.lambda_target;
  g(1) = (y.p_em_Pa - y.p_im_Pa) / 1e5 - s.dp_pump_max_bar;
  g(2) = y.omega_t_rad_s / s.omega_t_max_rad_s - 1.0;
  g(3) = y.p_em_Pa / 1e5 / s.p_em_max_bar - 1.0;
  g(4) = y.x_egr - s.x_egr_max;
  // EGR driving pressure, required only where the valve is open: phased in over the first
  // kEgrOpenPct of valve travel so the constraint is continuous (COBYLA needs that) and a closed
  // valve (no EGR, dp irrelevant) always meets it. Normalised like g(1), in bar.
  const double open = std::clamp(u_egr_pct / kEgrOpenPct, 0.0, 1.0);
  g(5) = s.dp_egr_min_bar > 0 ? open * (s.dp_egr_min_bar - (y.p_em_Pa - y.p_im_Pa) / 1e5) : -1.0;
  return g;
}

namespace {

// All starts in turn; the best feasible point of all of them wins (the steady-state map has flat
// regions, e.g. no EGR flow while p_em < p_im, where a single local search can stall).
void solve(Problem& p, const std::vector<Eigen::Vector2d>& starts) {
  for (const auto& u0 : starts) run_start(p, u0);
}

// The best lattice point over the box (feasible first, else least violating) as a start.
Eigen::Vector2d scan_start(Problem& p) {
  const CalibrationSettings& s = *p.s;
  Eigen::Vector2d best = s.u_start;
  double best_f = std::numeric_limits<double>::infinity(), best_v = best_f;
  for (int a = 0; a < s.scan; ++a)
    for (int b = 0; b < s.scan; ++b) {
      const double v[2] = {a / (s.scan - 1.0), b / (s.scan - 1.0)};
      p.evaluate(v);
      const double viol = p.last.converged ? p.last_g.maxCoeff() : 1e9;
      const bool feas = viol <= kFeasTol;
      const bool better =
          feas ? (best_v > kFeasTol || p.last_f < best_f) : (best_v > kFeasTol && viol < best_v);
      if (better) {
        best = p.to_u(v);
        best_f = p.last_f;
        best_v = feas ? 0.0 : viol;
      }
    }
  return best;
}

}  // namespace

CalibrationResult calibrate_point(const SteadyStateModel& model, double n_e_rpm, double fuel_mg,
                                  const CalibrationSettings& settings,
                                  const Eigen::Vector2d* warm) {
  CalibrationResult r;
  // First with the full lambda margin, then (near full load) with the smaller one.
  for (int attempt = 0; attempt < 2; ++attempt) {
    CalibrationSettings s = settings;
    if (attempt == 1) s.lambda_target = settings.lambda_target_full_load;
    Problem p;
    p.model = &model;
    p.n_e = n_e_rpm;
    p.fuel = fuel_mg;
    p.s = &s;
    // Starts: the neighbour's solution, the best point of a coarse lattice, the configured
    // guess, and EGR closed with the VGT half way (the point most likely to meet the smoke limit).
    std::vector<Eigen::Vector2d> starts;
    if (warm) starts.push_back(*warm);
    if (s.scan > 0) starts.push_back(scan_start(p));
    starts.push_back(s.u_start);
    starts.emplace_back(s.u_lo(0), 0.5 * (s.u_lo(1) + s.u_hi(1)));
    solve(p, starts);
    r.evaluations += p.evals;
    r.feasible = p.have_feasible;
    if (p.have_feasible) {
      r.u = p.best_u;
      r.steady = p.best_ss;
      r.max_violation = calibration_constraints(p.best_ss.y, p.best_u(0), s).maxCoeff();
      r.lambda_target = s.lambda_target;
      r.note = attempt == 0 ? ""
                            : "lambda margin reduced to " + std::to_string(s.lambda_target) +
                                  " (near full load)";
      return r;
    }
    r.u = p.least_u;
    r.steady = p.least_ss;
    r.max_violation = p.least_violation;
    r.note = p.least_ss.converged
                 ? "no steady state meets the calibration constraints (least violation " +
                       std::to_string(p.least_violation) +
                       " with lambda >= " + std::to_string(s.lambda_target) + ")"
                 : "no steady state found";
  }
  return r;
}

}  // namespace empc::grids
