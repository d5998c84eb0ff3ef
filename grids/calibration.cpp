#include "grids/calibration.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <nlopt.hpp>
#include <vector>

#include "grids/tolerances.hpp"

namespace empc::grids {

namespace {

constexpr int kConstraints = 7;
constexpr int kDrivingPressure = 5;  // the EGR driving-pressure bound, given only when on
constexpr int kBoost = 6;            // the boost bound, likewise
// The margin penalty's unit: a shortfall of 10 % of travel costs margin_weight.
constexpr double kMarginScale2 = 10.0 * 10.0;

// What each entry of calibration_constraints bounds, for the notes.
const char* const kConstraintNames[kConstraints] = {
    "the smoke limit lambda_O >= target",
    "the pumping loss p_em - p_im <= dp_pump_max",
    "the turbo speed bound",
    "the exhaust pressure bound",
    "the EGR-rate cap",
    "the EGR driving pressure p_em - p_im >= dp_egr_min",
    "the boost limit p_im <= p_im_max - p_im_margin"};

// One calibration problem: evaluates the steady state once per decision point and serves the
// objective and all constraints from that evaluation (COBYLA asks for them at the same point).
struct Problem {
  const SteadyStateModel* model = nullptr;
  double n_e = 0, fuel = 0;
  const CalibrationSettings* s = nullptr;
  Eigen::Vector2d lo{0, 0}, hi{100, 100};   // the search box of this attempt
  bool soft_margin = false;                 // the margins as a penalty (attempt 3)
  const Eigen::Vector2d* anchor = nullptr;  // smoothness pulls towards it (may be null)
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
    return lo + (hi - lo).cwiseProduct(Eigen::Vector2d(v[0], v[1]));
  }

  // The smoothness and (attempt 3) margin-shortfall terms, in the objective's units.
  double penalties(const Eigen::Vector2d& u) const {
    const Eigen::Array2d travel = (s->u_max - s->u_min).array();
    double f = 0;
    if (anchor) f += s->smooth_weight * ((u - *anchor).array() / travel).square().sum();
    if (soft_margin) {
      const Eigen::Array2d short_lo = (s->u_min + s->margin - u).array().max(0.0);
      const Eigen::Array2d short_hi = (u - s->u_max + s->margin).array().max(0.0);
      f += (s->margin_weight.array() * (short_lo.square() + short_hi.square()) / kMarginScale2)
               .sum();
    }
    return f;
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
      last_f = calibration_objective(last.y, u, *s) + penalties(u);
    }
    const double viol = last.converged ? last_g.maxCoeff() : std::numeric_limits<double>::max();
    if (viol <= tol::kCalibrationFeasible && last_f < best_f) {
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
  // The EGR driving-pressure and boost bounds are given to COBYLA only when they are on: a
  // constant constraint still changes COBYLA's path, and with a bound off the calibration must
  // be the one it was without it.
  refs.reserve(static_cast<std::size_t>(kConstraints));
  for (int k = 0; k < kConstraints; ++k)
    if ((k != kDrivingPressure || s.dp_egr_min_bar > 0) && (k != kBoost || s.p_im_max_bar > 0))
      refs.push_back({&p, k});
  for (auto& r : refs) opt.add_inequality_constraint(constraint, &r, tol::kCobylaConstraint);
  opt.set_maxeval(s.max_evals);
  opt.set_xtol_abs(tol::kCobylaStep);
  opt.set_initial_step(std::vector<double>{0.08, 0.08});
  Eigen::Vector2d v0 = (u0 - p.lo).cwiseQuotient(p.hi - p.lo);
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
  // boost in bar, like g(1)
  g(6) = s.p_im_max_bar > 0 ? y.p_im_Pa / 1e5 - (s.p_im_max_bar - s.p_im_margin_bar) : -1.0;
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
  Eigen::Vector2d best = s.u_start.cwiseMax(p.lo).cwiseMin(p.hi);
  double best_f = std::numeric_limits<double>::infinity(), best_v = best_f;
  for (int a = 0; a < s.scan; ++a)
    for (int b = 0; b < s.scan; ++b) {
      const double v[2] = {a / (s.scan - 1.0), b / (s.scan - 1.0)};
      p.evaluate(v);
      const double viol = p.last.converged ? p.last_g.maxCoeff() : 1e9;
      const bool feas = viol <= tol::kCalibrationFeasible;
      const bool better = feas ? (best_v > tol::kCalibrationFeasible || p.last_f < best_f)
                               : (best_v > tol::kCalibrationFeasible && viol < best_v);
      if (better) {
        best = p.to_u(v);
        best_f = p.last_f;
        best_v = feas ? 0.0 : viol;
      }
    }
  return best;
}

}  // namespace

Eigen::Vector2d stop_margin(const Eigen::Vector2d& u, const CalibrationSettings& s) {
  return (u - s.u_min).cwiseMin(s.u_max - u);
}

namespace {

std::string fmt_digits(double v, int digits) {
  char b[32];
  std::snprintf(b, sizeof b, "%.*f", digits, v);
  return b;
}
std::string fmt1(double v) {
  return fmt_digits(v, 1);
}
std::string fmt2(double v) {
  return fmt_digits(v, 2);
}

// One attempt of calibrate_point: a lambda target, a box and whether the margins are soft.
struct Attempt {
  double lambda_target;
  Eigen::Vector2d margin;  // the box is [u_min + margin, u_max - margin]
  bool soft;
  bool egr_shut = false;  // the EGR valve held at its lower stop (the box's EGR side closed)
};

// The width of the EGR side of an egr_shut box (% of valve travel): far below any flow the
// steady state resolves, and nonzero so the box maps onto COBYLA's unit square.
constexpr double kShutBoxPct = 1e-9;

Problem run_attempt(const SteadyStateModel& model, double n_e, double fuel,
                    const CalibrationSettings& s, const Attempt& a, const Eigen::Vector2d* warm,
                    const Eigen::Vector2d* anchor) {
  Problem p;
  p.model = &model;
  p.n_e = n_e;
  p.fuel = fuel;
  p.s = &s;
  p.lo = s.u_min + a.margin;
  p.hi = s.u_max - a.margin;
  p.soft_margin = a.soft;
  p.anchor = anchor;
  if (a.egr_shut) {
    p.lo(0) = s.u_min(0);
    p.hi(0) = s.u_min(0) + kShutBoxPct;
  }
  // Starts: the neighbour's solution, the best point of a coarse lattice, the configured guess,
  // and EGR closed with the VGT half way (the point most likely to meet the smoke limit).
  std::vector<Eigen::Vector2d> starts;
  if (warm) starts.push_back(*warm);
  if (s.scan > 0) starts.push_back(scan_start(p));
  starts.push_back(s.u_start);
  starts.emplace_back(p.lo(0), 0.5 * (p.lo(1) + p.hi(1)));
  solve(p, starts);
  return p;
}

// The constraint the least violating point of a failed attempt violates most, as a phrase.
std::string binding_constraint(const Problem& p) {
  if (!p.least_ss.converged) return "no steady state converged";
  const Eigen::VectorXd g = calibration_constraints(p.least_ss.y, p.least_u(0), *p.s);
  Eigen::Index k = 0;
  g.maxCoeff(&k);
  return std::string(kConstraintNames[k]) + " (violated by " + fmt1(100 * g(k)) + " %)";
}

std::string margin_note(const CalibrationResult& r, const CalibrationSettings& s,
                        const std::string& cause) {
  return "margin from the stops below " + fmt1(s.margin(0)) + " / " + fmt1(s.margin(1)) +
         " %: EGR " + fmt1(r.margin(0)) + ", VGT " + fmt1(r.margin(1)) +
         " %; with the full margin " + cause;
}

// calibration.x_egr_min: a feasible point r whose EGR rate is below it is calibrated again with
// the valve shut, first with the VGT's full margin, then with the margin as a penalty; the first
// feasible one replaces r. Returns whether it did.
bool shut_egr(const SteadyStateModel& model, double n_e, double fuel, const CalibrationSettings& s,
              const Eigen::Vector2d* anchor, CalibrationResult& r) {
  if (!(s.x_egr_min > 0) || !(r.steady.y.x_egr < s.x_egr_min) || !(r.u(0) > s.u_min(0)))
    return false;
  CalibrationSettings sk = s;
  sk.lambda_target = r.lambda_target;
  for (const bool soft : {false, true}) {
    const Attempt a{r.lambda_target, soft ? s.margin_min : s.margin, soft, true};
    const Problem p = run_attempt(model, n_e, fuel, sk, a, nullptr, anchor);
    r.evaluations += p.evals;
    if (!p.have_feasible) continue;
    const double x_egr_was = r.steady.y.x_egr;
    r.u = p.best_u;
    r.steady = p.best_ss;
    r.max_violation = calibration_constraints(p.best_ss.y, p.best_u(0), sk).maxCoeff();
    r.margin = stop_margin(r.u, s);
    r.margin_forced = (r.margin.array() < s.margin.array() - tol::kMarginForced).any();
    r.note = "EGR shut: the best steady state had x_egr " + fmt_digits(x_egr_was, 3) +
             ", below calibration.x_egr_min " + fmt_digits(s.x_egr_min, 3);
    return true;
  }
  return false;
}

}  // namespace

CalibrationResult calibrate_point(const SteadyStateModel& model, double n_e_rpm, double fuel_mg,
                                  const CalibrationSettings& settings, const Eigen::Vector2d* warm,
                                  const Eigen::Vector2d* anchor) {
  const CalibrationSettings& s = settings;
  const Attempt attempts[3] = {{s.lambda_target, s.margin, false},
                               {s.lambda_target_full_load, s.margin, false},
                               {s.lambda_target_full_load, s.margin_min, true}};
  CalibrationResult r;
  std::string cause;       // why attempt 2 failed, for the note of attempt 3
  std::string last_cause;  // why the last failed attempt failed
  for (int k = 0; k < 3; ++k) {
    CalibrationSettings sk = s;
    sk.lambda_target = attempts[k].lambda_target;
    const Problem p = run_attempt(model, n_e_rpm, fuel_mg, sk, attempts[k], warm, anchor);
    r.evaluations += p.evals;
    if (!p.have_feasible) {
      last_cause = binding_constraint(p);
      if (k == 1) cause = last_cause;
      r.u = p.least_u;
      r.steady = p.least_ss;
      r.max_violation = p.least_violation;
      r.note = p.least_ss.converged
                   ? "no steady state meets the calibration constraints: " + last_cause +
                         " with lambda >= " + fmt2(sk.lambda_target)
                   : "no steady state found";
      continue;
    }
    r.feasible = true;
    r.note.clear();  // a failed earlier attempt's reason is not this point's note
    r.u = p.best_u;
    r.steady = p.best_ss;
    r.max_violation = calibration_constraints(p.best_ss.y, p.best_u(0), sk).maxCoeff();
    r.lambda_target = sk.lambda_target;
    r.margin = stop_margin(r.u, s);
    r.margin_forced = (r.margin.array() < s.margin.array() - tol::kMarginForced).any();
    // Say so only where the reduced target is what lambda actually sits near.
    if (k >= 1 && r.steady.y.lambda_O < s.lambda_target - tol::kCalibrationFeasible)
      r.note = "lambda margin reduced to " + fmt2(sk.lambda_target) + " (near full load)";
    if (r.margin_forced) r.note += (r.note.empty() ? "" : "; ") + margin_note(r, s, cause);
    shut_egr(model, n_e_rpm, fuel_mg, s, anchor, r);
    return r;
  }
  // Nothing meets the constraints within margin_min. With margin_min > 0, ask whether none
  // would: if so the engine cannot run there (a physical limit); if not, the config is wrong.
  if ((s.margin_min.array() > 0).any()) {
    const Attempt none{s.lambda_target_full_load, Eigen::Vector2d::Zero(), false};
    CalibrationSettings sk = s;
    sk.lambda_target = none.lambda_target;
    const Problem p = run_attempt(model, n_e_rpm, fuel_mg, sk, none, warm, nullptr);
    r.evaluations += p.evals;
    if (p.have_feasible)
      r.margin_error = "calibration.margin_min_pct [" + fmt1(s.margin_min(0)) + ", " +
                       fmt1(s.margin_min(1)) + "] cannot be met: " + last_cause +
                       ", while with no margin the point is feasible at u = (" + fmt1(p.best_u(0)) +
                       ", " + fmt1(p.best_u(1)) + ") %";
  }
  return r;
}

}  // namespace empc::grids
