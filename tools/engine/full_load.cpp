#include "tools/engine/full_load.hpp"

#include <algorithm>
#include <cmath>
#include <nlopt.hpp>
#include <numbers>
#include <optional>

#include "tools/engine/engine_steady.hpp"
#include "tools/engine/tolerances.hpp"

namespace empc::engine {

namespace {

// The optimisation's tolerances, all on the scaled problem (inputs in [0, 1], constraints of
// order one; SpeedProblem):
// NLopt's constraint tolerance: a limit (lambda, turbo speed, p_em) may be exceeded by 1e-6 of
// its scale, far below what the full-load curve resolves.
constexpr double kConstraintTol = 1e-6;
// NLopt stops when no input moves by more than this (1e-5 of its range: 0.001 % of the valve).
constexpr double kInputTol = 1e-5;
// A start's result counts as feasible within this: above kConstraintTol, since COBYLA's last
// point may sit on its constraint tolerance.
constexpr double kStartAcceptTol = 1e-5;
// The polished point is reported converged when it meets the limits within this.
constexpr double kConvergedTol = 1e-9;
// A tiny cost per unit of EGR opening settles the tie where the valve carries no flow (p_im
// above p_em): 0.01 Nm for the whole range.
constexpr double kEgrTieCost = 1e-5;
// The smoke limit counts as active within this of lambda_min; the fuel is then bisected until
// its bracket is this narrow (a fraction of the fuel range, far below a mg).
constexpr double kSmokeLimitActive = 1e-3;
constexpr double kBisectionWidth = 1e-12;

// One speed's optimisation: the steady state at candidate inputs, warm-started from the last
// converged one (NLopt moves in small steps, so Newton needs only a few iterations).
struct SpeedProblem {
  const EngineSteadyState& steady;
  const FullLoadOptions& o;
  double n_rpm;
  std::optional<State> warm;
  int evaluations = 0;

  struct Eval {
    bool ok = false;
    SteadyResult r;
  };

  Eval at(const double* z) {
    const InputRanges& rg = steady.model().parameters().ranges;
    grids::PlantInputs u{n_rpm, z[0] * rg.u_delta_max, z[1] * 100, z[2] * 100};
    ++evaluations;
    Eval e;
    e.r = steady.solve(u, warm);
    e.ok = e.r.converged;
    if (e.ok) warm = e.r.x;
    return e;
  }

  // Constraint values (<= 0 when satisfied), scaled to order one.
  void constraints(const Eval& e, double* c) const {
    if (!e.ok) {
      c[0] = c[1] = c[2] = 1;
      return;
    }
    const double p_amb = steady.model().parameters().p_amb;
    c[0] = o.lambda_min - e.r.s.lambda_air_fresh;
    c[1] = (e.r.s.omega_t - o.omega_t_max) / o.omega_t_max;
    c[2] = (e.r.s.p_em - o.p_em_max_rel * p_amb) / (o.p_em_max_rel * p_amb);
  }
};

bool feasible(const SpeedProblem& sp, const SpeedProblem::Eval& e, double tol) {
  double c[3];
  sp.constraints(e, c);
  return e.ok && c[0] <= tol && c[1] <= tol && c[2] <= tol;
}

// The best of NLopt's local searches (COBYLA) from each start: the feasible inputs (scaled to
// [0, 1]) with the most torque, if any.
std::optional<std::array<double, 3>> best_start(SpeedProblem& sp,
                                                const std::vector<std::array<double, 3>>& starts) {
  const InputRanges& rg = sp.steady.model().parameters().ranges;
  std::optional<std::array<double, 3>> best;
  double best_torque = -1e300;
  for (const auto& s0 : starts) {
    nlopt::opt opt(nlopt::LN_COBYLA, 3);
    opt.set_lower_bounds({0.0, rg.u_egr_min / 100, rg.u_vgt_min / 100});
    opt.set_upper_bounds({1.0, rg.u_egr_max / 100, rg.u_vgt_max / 100});
    opt.set_min_objective(
        [](unsigned, const double* z, double*, void* data) {
          auto* sp = static_cast<SpeedProblem*>(data);
          const auto e = sp->at(z);
          return e.ok ? -e.r.s.M_e / 1000 + kEgrTieCost * z[1] : 10.0;
        },
        &sp);
    opt.add_inequality_mconstraint(
        [](unsigned, double* c, unsigned, const double* z, double*, void* data) {
          auto* sp = static_cast<SpeedProblem*>(data);
          sp->constraints(sp->at(z), c);
        },
        &sp, {kConstraintTol, kConstraintTol, kConstraintTol});
    opt.set_xtol_abs(kInputTol);
    opt.set_maxeval(300);
    opt.set_initial_step(0.05);
    std::vector<double> z(s0.begin(), s0.end());
    double f = 0;
    try {
      opt.optimize(z, f);
    } catch (const std::exception&) {
      continue;  // a failed start (roundoff, limits) leaves the others
    }
    const auto e = sp.at(z.data());
    if (feasible(sp, e, kStartAcceptTol) && e.r.s.M_e > best_torque) {
      best_torque = e.r.s.M_e;
      best = std::array<double, 3>{z[0], z[1], z[2]};
    }
  }
  return best;
}

// Polish: with the smoke limit active, put u_delta exactly on it (lambda falls as fuel rises),
// by bisection on the fuel; z is moved there and its steady state returned.
SpeedProblem::Eval polish_on_smoke_limit(SpeedProblem& sp, std::array<double, 3>& z) {
  auto e = sp.at(z.data());
  if (e.r.s.lambda_air_fresh < sp.o.lambda_min + kSmokeLimitActive) {
    double lo = z[0] * 0.9, hi = std::min(1.0, z[0] * 1.1);
    for (int k = 0; k < 60 && hi - lo > kBisectionWidth; ++k) {
      std::array<double, 3> m = z;
      m[0] = 0.5 * (lo + hi);
      const auto em = sp.at(m.data());
      if (feasible(sp, em, 0))
        lo = m[0];
      else
        hi = m[0];
    }
    z[0] = lo;
    e = sp.at(z.data());
  }
  return e;
}

FullLoadPoint solve_speed(const EngineSteadyState& steady, const FullLoadOptions& o, double n,
                          const std::optional<std::array<double, 3>>& previous) {
  const InputRanges& rg = steady.model().parameters().ranges;
  SpeedProblem sp{steady, o, n, std::nullopt};
  std::vector<std::array<double, 3>> starts;
  if (previous) starts.push_back(*previous);
  starts.push_back({0.6, 0.0, 0.4});
  starts.push_back({0.5, 0.0, 0.7});
  const std::optional<std::array<double, 3>> best = best_start(sp, starts);

  FullLoadPoint pt;
  pt.n_rpm = n;
  if (!best) {
    pt.evaluations = sp.evaluations;
    return pt;
  }
  std::array<double, 3> z = *best;
  const SpeedProblem::Eval e = polish_on_smoke_limit(sp, z);
  pt.converged = feasible(sp, e, kConvergedTol);
  pt.M_e_Nm = e.r.s.M_e;
  pt.P_kW = pt.M_e_Nm * n * std::numbers::pi / 30 / 1000;
  pt.u_delta_mg = z[0] * rg.u_delta_max;
  pt.u_egr_pct = z[1] * 100;
  pt.u_vgt_pct = z[2] * 100;
  pt.lambda = e.r.s.lambda_air_fresh;
  pt.p_im_Pa = e.r.s.p_im;
  pt.p_em_Pa = e.r.s.p_em;
  pt.omega_t_rad_s = e.r.s.omega_t;
  pt.evaluations = sp.evaluations;
  return pt;
}

}  // namespace

FullLoadCurve::FullLoadCurve(std::vector<FullLoadPoint> points) : points_(std::move(points)) {
  if (points_.size() < 2) throw std::invalid_argument("full-load curve: needs two speeds or more");
}

double FullLoadCurve::interpolate(double n, double FullLoadPoint::*field) const {
  if (n <= points_.front().n_rpm) return points_.front().*field;
  if (n >= points_.back().n_rpm) return points_.back().*field;
  const auto it = std::upper_bound(points_.begin(), points_.end(), n,
                                   [](double v, const FullLoadPoint& p) { return v < p.n_rpm; });
  const FullLoadPoint& b = *it;
  const FullLoadPoint& a = *(it - 1);
  const double w = (n - a.n_rpm) / (b.n_rpm - a.n_rpm);
  return (1 - w) * (a.*field) + w * (b.*field);
}

double FullLoadCurve::torque_at(double n) const {
  return interpolate(n, &FullLoadPoint::M_e_Nm);
}
double FullLoadCurve::power_kW_at(double n) const {
  return torque_at(n) * n * std::numbers::pi / 30 / 1000;
}
double FullLoadCurve::u_egr_at(double n) const {
  return interpolate(n, &FullLoadPoint::u_egr_pct);
}
double FullLoadCurve::u_delta_at(double n) const {
  return interpolate(n, &FullLoadPoint::u_delta_mg);
}
double FullLoadCurve::u_vgt_at(double n) const {
  return interpolate(n, &FullLoadPoint::u_vgt_pct);
}

FullLoadCurve compute_full_load(const EngineParameters& p, const FullLoadOptions& o) {
  const EngineSteadyState steady(p);
  std::vector<FullLoadPoint> pts;
  std::optional<std::array<double, 3>> previous;
  const int n_speeds =
      static_cast<int>(std::floor((o.n_max - o.n_min) / o.n_step + kRoundoffSlack)) + 1;
  for (int i = 0; i < n_speeds; ++i) {
    const double n = std::min(o.n_max, o.n_min + i * o.n_step);
    FullLoadPoint pt = solve_speed(steady, o, n, previous);
    if (pt.converged)
      previous = std::array<double, 3>{pt.u_delta_mg / p.ranges.u_delta_max, pt.u_egr_pct / 100,
                                       pt.u_vgt_pct / 100};
    pts.push_back(pt);
  }
  return FullLoadCurve(std::move(pts));
}

Gtr4Speeds gtr4_speeds(const FullLoadCurve& curve, double n_idle) {
  Gtr4Speeds g;
  g.n_idle = n_idle;
  // A 1 rpm scan of the interpolated curve.
  const double lo = curve.n_min(), hi = curve.n_max();
  std::vector<double> n, P, M;
  for (double v = lo; v <= hi + kRoundoffSlack; v += 1) {
    n.push_back(v);
    M.push_back(curve.torque_at(v));
    P.push_back(curve.power_kW_at(v));
  }
  const std::size_t imax =
      static_cast<std::size_t>(std::max_element(P.begin(), P.end()) - P.begin());
  g.P_max_kW = P[imax];
  g.n_P_max = n[imax];
  const std::size_t mmax =
      static_cast<std::size_t>(std::max_element(M.begin(), M.end()) - M.begin());
  g.M_max_Nm = M[mmax];
  g.n_M_max = n[mmax];

  // Crossings, interpolated between the 1 rpm samples.
  auto lowest = [&](double frac) {
    const double level = frac * g.P_max_kW;
    if (P[0] >= level) return n[0];
    for (std::size_t i = 1; i < n.size(); ++i)
      if (P[i] >= level)
        return n[i - 1] + (level - P[i - 1]) / (P[i] - P[i - 1]) * (n[i] - n[i - 1]);
    return n.back();
  };
  auto highest = [&](double frac, const char* name) {
    const double level = frac * g.P_max_kW;
    if (P.back() >= level) {
      g.capped_at_top.push_back(name);
      return n.back();
    }
    for (std::size_t i = n.size() - 1; i-- > 0;)
      if (P[i] >= level) return n[i] + (P[i] - level) / (P[i] - P[i + 1]) * (n[i + 1] - n[i]);
    return n.front();
  };
  g.n_lo = lowest(0.55);
  g.n_hi = highest(0.70, "n_hi");
  g.n_95h = highest(0.95, "n_95h");

  // n_pref: 51 % of the torque integral from n_idle to n_95h (trapezoids on the 1 rpm scan).
  auto integral_to = [&](double upper) {
    double s = 0;
    for (std::size_t i = 1; i < n.size(); ++i) {
      const double a = std::max(n[i - 1], n_idle), b = std::min(n[i], upper);
      if (b <= a) continue;
      s += 0.5 * (curve.torque_at(a) + curve.torque_at(b)) * (b - a);
    }
    return s;
  };
  const double total = integral_to(g.n_95h);
  double a = n_idle, b = g.n_95h;
  for (int k = 0; k < 60; ++k) {
    const double m = 0.5 * (a + b);
    (integral_to(m) < 0.51 * total ? a : b) = m;
  }
  g.n_pref = 0.5 * (a + b);
  return g;
}

}  // namespace empc::engine
