#pragma once
// The WHTC drive cycle (UN GTR No. 4): the normalised 1 Hz table, its de-normalisation to engine
// speed and torque with the engine's full-load curve and GTR 4 speeds, and the fuel that gives
// that torque, as time series at the plant's sample time.
//
// Torque to fuel: a steady-state torque map M_e(n_e, u_delta) is built at the full-load curve's
// speeds (fuel 0..u_delta_max), with the actuators at the full-load curve's positions for that
// speed (so the map's top equals the full-load torque). The fuel at each instant inverts the map
// at the instant's speed (the map is increasing in fuel). Motoring rows get a fuel cut
// (u_delta = 0) and the map's motoring torque.
#include <filesystem>
#include <vector>

#include "tools/engine/engine_parameters.hpp"
#include "tools/engine/full_load.hpp"

namespace empc::engine {

// The normalised cycle as the CSV has it (time_s, speed_norm_percent, torque_norm_percent,
// motoring; torque empty on motoring rows).
struct NormalisedCycle {
  std::vector<double> time_s, speed_pct, torque_pct;
  std::vector<char> motoring;
};
NormalisedCycle load_normalised_cycle(const std::filesystem::path& csv);

class TorqueMap {
 public:
  TorqueMap(const EngineParameters& p, const FullLoadCurve& curve, double fuel_step_mg = 10);
  // Steady torque at (n, u_delta), bilinear in the map.
  double torque(double n_rpm, double u_delta_mg) const;
  // The fuel for torque T at speed n, within [0, full-load fuel at n].
  double fuel_for(double n_rpm, double torque_Nm) const;
  double motoring_torque(double n_rpm) const { return torque(n_rpm, 0); }
  double u_egr(double n_rpm) const { return curve_.u_egr_at(n_rpm); }
  double u_vgt(double n_rpm) const { return curve_.u_vgt_at(n_rpm); }
  int unconverged_nodes() const { return unconverged_; }

 private:
  // Torques at speed n on the fuel nodes (interpolated between speed nodes).
  void column(double n_rpm, std::vector<double>& out) const;
  FullLoadCurve curve_;
  std::vector<double> speeds_, fuels_;
  std::vector<double> M_;  // row-major (speed, fuel)
  int unconverged_ = 0;
};

// The cycle as the plant's input series.
struct DriveCycle {
  double dt_s = 0.02;
  std::vector<double> t_s, n_e_rpm, torque_Nm, u_delta_mg;
  std::vector<double> u_egr_pct, u_vgt_pct;  // the map's actuator positions (open-loop inputs)
  std::vector<char> motoring;
  Gtr4Speeds speeds;
  std::size_t size() const { return t_s.size(); }
};

// De-normalises (GTR 4): n = n_norm/100 (0.45 n_lo + 0.45 n_pref + 0.1 n_hi - n_idle) 2.0327 +
// n_idle, torque = torque_norm/100 M_full(n); values between the 1 Hz rows are linear, an
// instant is motoring when the nearest row is. The cycle's first row (1 s) is t = 0.
DriveCycle denormalise(const NormalisedCycle& c, const FullLoadCurve& curve, const Gtr4Speeds& g,
                       const TorqueMap& map, double dt_s = 0.02);

// Everything in one call: full-load curve, GTR 4 speeds, torque map, de-normalisation.
// `cycle_csv` empty = the shipped WHTC.
DriveCycle make_whtc(const EngineParameters& p, const std::filesystem::path& cycle_csv = {},
                     double n_idle = 600, double dt_s = 0.02);

// CSV with columns t_s, n_e_rpm, torque_Nm, u_delta_mg.
std::string drive_cycle_csv(const DriveCycle& c);

}  // namespace empc::engine
