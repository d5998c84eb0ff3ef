#pragma once
// The continuous-time mean-value model (MODEL.md in data/engine/): 8 states, the right-hand side
// and every intermediate signal. This is a pure function of (state, inputs): the dead times live
// in the plant (engine_plant.hpp), which feeds the RHS the already-delayed actuator commands.
//
// Cylinder-out temperature: the reference implementation takes one step of the (x_r, T_1) fixed
// point per time step, starting from the previous step's values, which makes its result depend on
// the solver's step sequence. Here the fixed point is iterated to convergence inside every RHS
// call, always from the parameter file's (x_r_Init, T_1_Init), so the RHS stays a deterministic,
// history-free function an adaptive solver and a Newton method can both use. The map is a strong
// contraction (x_r is a few percent), so it converges in a handful of iterations.
#include <array>

#include "tools/engine/engine_parameters.hpp"

namespace empc::engine {

// State layout.
enum StateIndex : int {
  kPim = 0,     // intake manifold pressure [Pa]
  kPem = 1,     // exhaust manifold pressure [Pa]
  kXOim = 2,    // intake oxygen mass fraction
  kXOem = 3,    // exhaust oxygen mass fraction
  kOmegaT = 4,  // turbo speed [rad/s]
  kUegr1 = 5,   // EGR actuator lag states [%]
  kUegr2 = 6,
  kUvgt = 7,  // VGT actuator state [%]
  kStates = 8
};
using State = std::array<double, kStates>;

// Inputs to the RHS: the actuator commands are the ones that arrive after the dead times.
struct ModelInputs {
  double n_e_rpm = 1500, u_delta_mg = 100;
  double u_egr_pct = 0, u_vgt_pct = 50;
};

// Every signal of one RHS evaluation.
struct Signals {
  double p_im, p_em, X_Oim, X_Oem, omega_t;
  double u_egr_act, u_vgt_act;
  double W_c, W_egr, W_t, W_ei, W_eo, W_f;
  double x_egr, lambda_O, lambda_air_fresh, X_Oe;
  double T_e, T_em, x_r, T_1;
  double M_e;
  double P_c, P_t_eta_m, eta_c, eta_tm, BSR, Pi_c, Pi_t, Pi_egr;
  int fixed_point_iterations;
};

// Saturations of the reference implementation and the guards that keep the equations defined.
struct ModelLimits {
  double p_im_min_rel = 0.5, p_im_max_rel = 10;  // p_im kept in [0.5, 10] p_amb
  double p_em_min_rel = 0.5;                     // guard (the exhaust never falls this low)
  double omega_t_min = 100;                      // guard against division by turbo speed [rad/s]
  double x_egr_max = 0.9;
  double lambda_max = 100;  // lambda_O reported at most this (a fuel cut reads lambda_max)
  double T_e_max = 1500, T_1_min = 273;
};

// The indicated work of one mg of fuel per cycle and cylinder at lambda_O >= 1, over the engine's
// cycle [J/mg]: the model's M_e = (this min(1, lambda_O) u_delta - pumping - friction) / (4 pi).
double indicated_work_per_mg(const EngineParameters& p);
// The same as torque [Nm/mg]: M_e's slope in the fuel (what a smoke limiter's withheld fuel
// costs the driver).
double indicated_torque_per_mg(const EngineParameters& p);

class EngineModel {
 public:
  explicit EngineModel(EngineParameters p);

  const EngineParameters& parameters() const { return p_; }
  const ModelLimits& limits() const { return lim_; }

  // dx/dt. The state saturations behave as integrator limits: at a bound, a derivative pointing
  // outward is zeroed (clamp_state() puts the state back on the bound after a step).
  void derivatives(const State& x, const ModelInputs& u, State& dxdt) const;
  // dx/dt and all signals.
  void evaluate(const State& x, const ModelInputs& u, State& dxdt, Signals& s) const;
  Signals signals(const State& x, const ModelInputs& u) const;
  void clamp_state(State& x) const;

  // A state to start from when nothing better is known: ambient manifolds, fresh air, the turbo
  // at the file's initial speed and the actuators at the commands.
  State initial_state(const ModelInputs& u) const;

  // Number of RHS evaluations since construction (for benchmarks). Not thread-safe by design:
  // each plant owns its model copy.
  long rhs_evaluations() const { return rhs_count_; }

 private:
  // The steps of evaluate(), in the order each needs the signals of the ones before it.
  void clamped_states(const State& x, Signals& s) const;  // the states within their guards
  void cylinder_flows(const ModelInputs& u, Signals& s) const;
  void cylinder_out_temperature(Signals& s) const;  // the (x_r, T_1) fixed point, T_e, T_em
  void torque(const ModelInputs& u, Signals& s) const;
  void egr_valve(const State& x, double sqrt_TR, Signals& s) const;
  void turbine(const State& x, double sqrt_TR, Signals& s) const;
  void compressor(Signals& s) const;
  void state_equations(const State& x, const ModelInputs& u, const Signals& s, State& dxdt) const;

  EngineParameters p_;
  ModelLimits lim_;
  // Constants derived once from the parameters.
  double rc_g1_, rc_1g_, inv_ga_, pipe_hA_, ig_factor_, wc_factor_, egr_vmax_;
  mutable long rhs_count_ = 0;
};

}  // namespace empc::engine
