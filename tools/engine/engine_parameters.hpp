#pragma once
// The parameters of the Wahlstrom & Eriksson (2011) mean-value engine model, read from the JSON
// file shipped in data/engine/ (or one the user passes with --engine). Every value is required
// and must be finite; a missing or bad one raises InputError naming its dotted key, e.g.
// "parameters.turbine.K_t".
#include <array>
#include <filesystem>
#include <string>

namespace empc::engine {

// Validated ranges of the operating and actuator inputs (file key "input_ranges").
struct InputRanges {
  double n_e_min = 500, n_e_max = 2000;    // rpm
  double u_delta_max = 250;                // mg/cycle/cylinder (0 = fuel cut is allowed)
  double u_egr_min = 0, u_egr_max = 100;   // % open
  double u_vgt_min = 20, u_vgt_max = 100;  // % open
};

struct EngineParameters {
  std::string source;  // the file it came from (for messages)
  InputRanges ranges;

  // gas
  double c_pa, c_pe, R_a, R_e, c_va, c_ve, gamma_a, gamma_e, gamma_c;
  // ambient
  double T_amb, p_amb, T_w;
  // manifolds
  double V_im, V_em, T_im, p_im_init, p_em_init;
  // cylinder
  double V_d, r_c, n_cyl, q_HV, AFs, X_Oc;
  std::array<double, 3> c_vol;  // eta_vol = c_vol[0] sqrt(p_im) + c_vol[1] sqrt(n_e) + c_vol[2]
  double eta_igch;
  std::array<double, 3> c_fric;  // friction polynomial in n_e/1000, highest power first
  double eta_sc, x_cv, T_1_init, x_r_init;
  // exhaust pipe
  double h_tot, d_pipe, l_pipe, n_pipe;
  // EGR valve and actuator
  double A_egrmax, Pi_egropt;
  std::array<double, 3> c_egr;  // c_egr1 v^2 + c_egr2 v + c_egr3
  double tau_degr, tau_egr1, tau_egr2, K_egr;
  // turbine and VGT actuator
  double A_vgtmax, R_t, BSR_opt;
  std::array<double, 3> c_m;  // c_m1, c_m2, c_m3
  double w_tlin, c_mlin, eta_tmmax, K_t, c_f1, c_f2, c_vgt1, c_vgt2, tau_vgt, tau_dvgt;
  // compressor
  double R_c, c_psi2, c_phi2;
  std::array<double, 3> c_wpsi, c_wphi;  // polynomials in omega_t, highest power first
  std::array<double, 4> Q_c;             // row-major 2 x 2
  double eta_cmax, w_copt, pi_copt, c_pi;
  // turbo
  double J_t, omega_t_init;
};

// Reads and checks the parameter file. Besides presence and finiteness, values that the
// equations divide by or take roots of must be positive (volumes, time constants, ...).
EngineParameters load_engine_parameters(const std::filesystem::path& path);

// The shipped parameter file: $EMPC_ENGINE_FILE if set, else data/engine/... below the source
// tree (EMPC_SOURCE_DIR) or next to the executable's parent folder.
std::filesystem::path default_engine_parameter_path();
// The shipped WHTC cycle (data/cycles/whtc.csv), located the same way.
std::filesystem::path default_whtc_path();

}  // namespace empc::engine
