#pragma once
// The full-load torque curve of the engine model and the GTR 4 reference speeds derived from it.
//
// At each speed the largest steady torque is found with NLopt (COBYLA, derivative-free, from a
// few starting points) over u_delta in [0, u_delta_max], u_egr and u_vgt in their ranges, subject
// to the smoke limit lambda >= lambda_min (air-fuel ratio of the fresh air alone, W_c / (AFs W_f):
// the oxygen the EGR brings back is not counted), turbo speed <= omega_t_max and
// p_em <= p_em_max_rel p_amb, at a converged equilibrium.
#include <vector>

#include "tools/engine/engine_parameters.hpp"

namespace empc::engine {

struct FullLoadOptions {
  double n_min = 500, n_max = 2000, n_step = 50;  // rpm
  double lambda_min = 1.2;
  double omega_t_max = 200000 * 3.14159265358979323846 / 30;  // 200 000 rpm
  double p_em_max_rel = 20;
};

struct FullLoadPoint {
  double n_rpm = 0, M_e_Nm = 0, P_kW = 0;
  double u_delta_mg = 0, u_egr_pct = 0, u_vgt_pct = 0;  // the maximizing inputs
  double lambda = 0, p_im_Pa = 0, p_em_Pa = 0, omega_t_rad_s = 0;
  bool converged = false;
  int evaluations = 0;  // steady states NLopt asked for
};

class FullLoadCurve {
 public:
  explicit FullLoadCurve(std::vector<FullLoadPoint> points);
  const std::vector<FullLoadPoint>& points() const { return points_; }
  // Linear interpolation over speed, clamped to the curve's range.
  double torque_at(double n_rpm) const;
  double power_kW_at(double n_rpm) const;
  // The maximizing actuator positions at n (interpolated).
  double u_egr_at(double n_rpm) const;
  double u_vgt_at(double n_rpm) const;
  double u_delta_at(double n_rpm) const;
  double n_min() const { return points_.front().n_rpm; }
  double n_max() const { return points_.back().n_rpm; }

 private:
  double interpolate(double n_rpm, double FullLoadPoint::*field) const;
  std::vector<FullLoadPoint> points_;
};

FullLoadCurve compute_full_load(const EngineParameters& p, const FullLoadOptions& o = {});

// GTR 4 reference speeds (rpm). n_lo: lowest speed with 55 % of the maximum power; n_hi and
// n_95h: highest speeds with 70 % and 95 % of it; n_pref: where the integral of the full-load
// torque from n_idle reaches 51 % of the integral from n_idle to n_95h. Where the power has not
// dropped to a level by the curve's top speed (the model's range ends at 2000 rpm), that speed is
// the top speed, and `capped_at_top` lists which.
struct Gtr4Speeds {
  double n_idle = 600, n_lo = 0, n_pref = 0, n_hi = 0, n_95h = 0;
  double P_max_kW = 0, n_P_max = 0, M_max_Nm = 0, n_M_max = 0;
  std::vector<std::string> capped_at_top;
};

// n_idle is not a property of the curve: the default 600 rpm is a typical heavy-duty idle, above
// the model's lowest speed (500 rpm) so that WHTC's idle sits inside the validated range.
Gtr4Speeds gtr4_speeds(const FullLoadCurve& curve, double n_idle = 600);

}  // namespace empc::engine
