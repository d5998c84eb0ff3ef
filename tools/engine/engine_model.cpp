#include "tools/engine/engine_model.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace empc::engine {

namespace {

constexpr double kPi = std::numbers::pi;

// The (x_r, T_1) fixed point stops when T_1 moves by at most this fraction and x_r (a few
// percent) by at most kFixedPointTolXr: far below what the plant resolves (its integrator's
// tolerances are 1e-6) and well above double rounding (1e-16), so the loop stops once the
// values have settled instead of chasing rounding noise.
constexpr double kFixedPointRelTolT1 = 1e-11;
constexpr double kFixedPointTolXr = 1e-13;
// A cap, never reached in practice: the map is a strong contraction (see engine_model.hpp).
constexpr int kFixedPointMaxIterations = 50;
// x_p^(-1/gamma_a) = 1 - eps/gamma_a + O(eps^2): the shipped x_cv is ~1e-14, so x_p - 1 is tiny
// and the first-order series is exact in double precision (the next term is below 1e-16 when
// |eps| < 1e-8); it saves two transcendental calls per fixed-point iteration.
constexpr double kSeriesExactBelow = 1e-8;
// The turbine's pressure ratio is kept below 1: its flow has sqrt(1 - Pi_t^K_t) and its blade
// speed ratio divides by sqrt(1 - Pi_t^(1 - 1/gamma_e)), both zero at Pi_t = 1.
constexpr double kTurbinePiMax = 0.9999;
// The compressor's smallest mass flow [kg/s]: where the map's Phi_c reaches 0 the flow stays
// positive, so x_egr = W_egr / (W_egr + W_c) and the fresh-air lambda stay defined.
constexpr double kCompressorFlowMin = 1e-4;
// The integrator limit of a state with no upper bound.
constexpr double kNoBound = 1e300;

double poly2(const std::array<double, 3>& c, double x) {
  return (c[0] * x + c[1]) * x + c[2];
}

// Integrator limit: no derivative pushes the state further past a bound.
double limited(double x, double lo, double hi, double dxdt) {
  if (x <= lo && dxdt < 0) return 0;
  if (x >= hi && dxdt > 0) return 0;
  return dxdt;
}

}  // namespace

double indicated_work_per_mg(const EngineParameters& p) {
  return p.eta_igch * (1 - std::pow(p.r_c, 1 - p.gamma_c)) * 1e-6 * p.n_cyl * p.q_HV;
}

double indicated_torque_per_mg(const EngineParameters& p) {
  return indicated_work_per_mg(p) / (4 * kPi);
}

EngineModel::EngineModel(EngineParameters p) : p_(std::move(p)) {
  rc_g1_ = std::pow(p_.r_c, p_.gamma_a - 1);
  rc_1g_ = 1 / rc_g1_;
  inv_ga_ = 1 / p_.gamma_a;
  pipe_hA_ = p_.h_tot * kPi * p_.d_pipe * p_.l_pipe * p_.n_pipe;
  ig_factor_ = indicated_work_per_mg(p_);
  wc_factor_ = p_.p_amb * kPi * p_.R_c * p_.R_c * p_.R_c / (p_.R_a * p_.T_amb);
  egr_vmax_ = -p_.c_egr[1] / (2 * p_.c_egr[0]);
}

State EngineModel::initial_state(const ModelInputs& u) const {
  State x{};
  x[kPim] = p_.p_im_init;
  x[kPem] = p_.p_em_init;
  x[kXOim] = p_.X_Oc;
  x[kXOem] = p_.X_Oc;
  x[kOmegaT] = p_.omega_t_init;
  x[kUegr1] = x[kUegr2] = u.u_egr_pct;
  x[kUvgt] = u.u_vgt_pct;
  return x;
}

void EngineModel::clamp_state(State& x) const {
  x[kPim] = std::clamp(x[kPim], lim_.p_im_min_rel * p_.p_amb, lim_.p_im_max_rel * p_.p_amb);
  x[kPem] = std::max(x[kPem], lim_.p_em_min_rel * p_.p_amb);
  x[kXOim] = std::clamp(x[kXOim], 0.0, p_.X_Oc);
  x[kXOem] = std::clamp(x[kXOem], 0.0, p_.X_Oc);
  x[kOmegaT] = std::max(x[kOmegaT], lim_.omega_t_min);
}

void EngineModel::derivatives(const State& x, const ModelInputs& u, State& dxdt) const {
  Signals s;
  evaluate(x, u, dxdt, s);
}

Signals EngineModel::signals(const State& x, const ModelInputs& u) const {
  Signals s;
  State d;
  evaluate(x, u, d, s);
  return s;
}

void EngineModel::evaluate(const State& x, const ModelInputs& u, State& dxdt, Signals& s) const {
  ++rhs_count_;
  clamped_states(x, s);
  cylinder_flows(u, s);
  cylinder_out_temperature(s);
  torque(u, s);
  // sqrt(T_em R_e): the EGR valve's and the turbine's flows both divide by it.
  const double sqrt_TR = std::sqrt(s.T_em * p_.R_e);
  egr_valve(x, sqrt_TR, s);
  turbine(x, sqrt_TR, s);
  compressor(s);
  s.x_egr = std::min(lim_.x_egr_max, s.W_egr / (s.W_egr + s.W_c));
  s.lambda_air_fresh =
      s.W_f > 0 ? std::min(lim_.lambda_max, s.W_c / (s.W_f * p_.AFs)) : lim_.lambda_max;
  state_equations(x, u, s, dxdt);
}

void EngineModel::clamped_states(const State& x, Signals& s) const {
  const EngineParameters& p = p_;
  s.p_im = std::clamp(x[kPim], lim_.p_im_min_rel * p.p_amb, lim_.p_im_max_rel * p.p_amb);
  s.p_em = std::max(x[kPem], lim_.p_em_min_rel * p.p_amb);
  s.X_Oim = std::clamp(x[kXOim], 0.0, p.X_Oc);
  s.X_Oem = std::clamp(x[kXOem], 0.0, p.X_Oc);
  s.omega_t = std::max(x[kOmegaT], lim_.omega_t_min);
}

void EngineModel::cylinder_flows(const ModelInputs& u, Signals& s) const {
  const EngineParameters& p = p_;
  const double p_im = s.p_im, X_Oim = s.X_Oim, n_e = u.n_e_rpm;
  const double eta_vol = p.c_vol[0] * std::sqrt(p_im) + p.c_vol[1] * std::sqrt(n_e) + p.c_vol[2];
  const double W_ei = eta_vol * p_im * n_e * p.V_d / (120 * p.R_a * p.T_im);
  const double W_f = 1e-6 * u.u_delta_mg * n_e * p.n_cyl / 120;
  const double W_eo = W_f + W_ei;
  const double fuel_O2 = W_f * p.AFs * p.X_Oc;
  s.lambda_O = fuel_O2 > W_ei * X_Oim / lim_.lambda_max ? W_ei * X_Oim / fuel_O2 : lim_.lambda_max;
  s.X_Oe = std::max(0.0, (W_ei * X_Oim - fuel_O2) / W_eo);
  s.W_ei = W_ei;
  s.W_f = W_f;
  s.W_eo = W_eo;
}

void EngineModel::cylinder_out_temperature(Signals& s) const {
  const EngineParameters& p = p_;
  const double Pi_e = s.p_em / s.p_im;
  const double Pi_e_a = std::pow(Pi_e, inv_ga_);  // Pi_e^(1/gamma_a)
  const double Pi_e_b = Pi_e / Pi_e_a;            // Pi_e^(1 - 1/gamma_a)
  const double q_fuel = s.W_f * p.q_HV / s.W_eo;
  double x_r = p.x_r_init, T_1 = p.T_1_init, T_e = p.T_1_init;
  int it = 0;
  for (; it < kFixedPointMaxIterations; ++it) {
    const double q_in = q_fuel * (1 - x_r);
    const double T1c = T_1 * rc_g1_;
    const double eps_p = q_in * p.x_cv / (p.c_va * T1c);
    const double x_p = 1 + eps_p;
    const double x_v = 1 + q_in * (1 - p.x_cv) / (p.c_pa * (q_in * p.x_cv / p.c_va + T1c));
    // x_p^(-1/gamma_a), by its first-order series where that is exact (kSeriesExactBelow).
    const double xp_a = std::abs(eps_p) < kSeriesExactBelow
                            ? 1 - inv_ga_ * eps_p
                            : std::exp(-inv_ga_ * std::log1p(eps_p));
    const double xr_new = std::clamp(Pi_e_a * xp_a / (p.r_c * x_v), 0.0, 1.0);
    const double xp_b = 1 / (x_p * xp_a);  // x_p^(1/gamma_a - 1)
    T_e = std::min(lim_.T_e_max, p.eta_sc * Pi_e_b * rc_1g_ * xp_b *
                                     (q_in * ((1 - p.x_cv) / p.c_pa + p.x_cv / p.c_va) + T1c));
    const double T1_new = std::max(lim_.T_1_min, xr_new * T_e + (1 - xr_new) * p.T_im);
    const bool done = std::abs(T1_new - T_1) <= kFixedPointRelTolT1 * T1_new &&
                      std::abs(xr_new - x_r) <= kFixedPointTolXr;
    x_r = xr_new;
    T_1 = T1_new;
    if (done) break;
  }
  s.fixed_point_iterations = it + 1;
  s.x_r = x_r;
  s.T_1 = T_1;
  s.T_e = T_e;
  s.T_em = p.T_w + (T_e - p.T_w) * std::exp(-pipe_hA_ / (s.W_eo * p.c_pe));
}

void EngineModel::torque(const ModelInputs& u, Signals& s) const {
  const EngineParameters& p = p_;
  const double n_k = u.n_e_rpm / 1000;
  s.M_e = (ig_factor_ * std::min(1.0, s.lambda_O) * u.u_delta_mg - p.V_d * (s.p_em - s.p_im) -
           p.V_d * 1e5 * poly2(p.c_fric, n_k)) /
          (4 * kPi);
}

void EngineModel::egr_valve(const State& x, double sqrt_TR, Signals& s) const {
  const EngineParameters& p = p_;
  const double u_egr_act = p.K_egr * x[kUegr1] - (p.K_egr - 1) * x[kUegr2];
  s.u_egr_act = u_egr_act;
  const double v = std::min(u_egr_act, egr_vmax_);
  const double f_egr = std::max(0.0, poly2(p.c_egr, v));
  const double Pi_egr = std::clamp(s.p_im / s.p_em, p.Pi_egropt, 1.0);
  const double r_egr = (1 - Pi_egr) / (1 - p.Pi_egropt) - 1;
  const double Psi_egr = 1 - r_egr * r_egr;
  s.Pi_egr = Pi_egr;
  s.W_egr = p.A_egrmax * f_egr * s.p_em * Psi_egr / sqrt_TR;
}

void EngineModel::turbine(const State& x, double sqrt_TR, Signals& s) const {
  const EngineParameters& p = p_;
  const double p_em = s.p_em, w_t = s.omega_t, T_em = s.T_em;
  const double Pi_t = std::min(p.p_amb / p_em, kTurbinePiMax);
  const double u_vgt_act = x[kUvgt];
  s.u_vgt_act = u_vgt_act;
  const double rv = (u_vgt_act - p.c_vgt2) / p.c_vgt1;
  const double f_vgt = std::max(0.0, p.c_f2 + p.c_f1 * std::sqrt(std::max(0.0, 1 - rv * rv)));
  const double W_t = p.A_vgtmax * p_em * std::sqrt(1 - std::pow(Pi_t, p.K_t)) * f_vgt / sqrt_TR;
  const double dT_t_rel = 1 - std::pow(Pi_t, 1 - 1 / p.gamma_e);
  const double BSR =
      std::clamp(p.R_t * w_t / std::sqrt(2 * p.c_pe * T_em * dT_t_rel), 0.0, 2 * p.BSR_opt);
  const double wm = std::max(w_t, p.c_m[1]);
  const double c_m = wm >= p.w_tlin ? p.c_m[0] * std::pow(wm - p.c_m[1], p.c_m[2])
                                    : p.c_mlin * (wm - p.c_m[1]) / (p.w_tlin - p.c_m[1]);
  const double eta_tm =
      std::clamp(p.eta_tmmax - c_m * (BSR - p.BSR_opt) * (BSR - p.BSR_opt), 0.2, 1.0);
  s.Pi_t = Pi_t;
  s.W_t = W_t;
  s.BSR = BSR;
  s.eta_tm = eta_tm;
  s.P_t_eta_m = W_t * p.c_pe * T_em * dT_t_rel * eta_tm;
}

void EngineModel::compressor(Signals& s) const {
  const EngineParameters& p = p_;
  const double w_t = s.omega_t;
  const double Pi_c = std::max(1.0, s.p_im / p.p_amb);
  const double dT_c_rel = std::pow(Pi_c, 1 - inv_ga_) - 1;
  const double Psi_c = 2 * p.c_pa * p.T_amb * dT_c_rel / (p.R_c * p.R_c * w_t * w_t);
  const double c_psi1 = std::max(0.0, poly2(p.c_wpsi, w_t));
  const double c_phi1 = std::max(0.1, poly2(p.c_wphi, w_t));
  const double dpsi = Psi_c - p.c_psi2;
  const double Phi_c =
      std::max(0.0, p.c_phi2 + std::sqrt(std::max(0.0, 1 - c_psi1 * dpsi * dpsi) / c_phi1));
  const double W_c = std::max(kCompressorFlowMin, wc_factor_ * w_t * Phi_c);
  const double chi0 = W_c - p.w_copt, chi1 = std::pow(Pi_c - 1, p.c_pi) - p.pi_copt;
  const double quad =
      chi0 * (p.Q_c[0] * chi0 + p.Q_c[1] * chi1) + chi1 * (p.Q_c[2] * chi0 + p.Q_c[3] * chi1);
  const double eta_c = std::max(0.2, p.eta_cmax - quad);
  s.Pi_c = Pi_c;
  s.W_c = W_c;
  s.eta_c = eta_c;
  s.P_c = W_c * p.c_pa * p.T_amb * dT_c_rel / eta_c;
}

void EngineModel::state_equations(const State& x, const ModelInputs& u, const Signals& s,
                                  State& dxdt) const {
  const EngineParameters& p = p_;
  const double p_im_lo = lim_.p_im_min_rel * p.p_amb, p_im_hi = lim_.p_im_max_rel * p.p_amb;
  const double k_im = p.R_a * p.T_im / p.V_im;
  const double k_em = p.R_e * s.T_em / p.V_em;
  dxdt[kPim] = limited(x[kPim], p_im_lo, p_im_hi, k_im * (s.W_c + s.W_egr - s.W_ei));
  dxdt[kPem] =
      limited(x[kPem], lim_.p_em_min_rel * p.p_amb, kNoBound, k_em * (s.W_eo - s.W_t - s.W_egr));
  dxdt[kXOim] = k_im * ((s.X_Oem - s.X_Oim) * s.W_egr + (p.X_Oc - s.X_Oim) * s.W_c) / s.p_im;
  dxdt[kXOem] = k_em * (s.X_Oe - s.X_Oem) * s.W_eo / s.p_em;
  dxdt[kOmegaT] =
      limited(x[kOmegaT], lim_.omega_t_min, kNoBound, (s.P_t_eta_m - s.P_c) / (p.J_t * s.omega_t));
  dxdt[kUegr1] = (u.u_egr_pct - x[kUegr1]) / p.tau_egr1;
  dxdt[kUegr2] = (u.u_egr_pct - x[kUegr2]) / p.tau_egr2;
  dxdt[kUvgt] = (u.u_vgt_pct - x[kUvgt]) / p.tau_vgt;
}

}  // namespace empc::engine
