#pragma once
// What grids/ needs of an engine, whichever model stands behind it: one 20 ms sample of the air
// path with the inputs held, and steady states. tools/engine implements it with the mean-value
// model; tests may implement it with a known linear system (so identification can be checked
// against the true matrices).
#include <memory>

namespace empc::grids {

// Actuator and operating inputs, held constant over one sample.
struct PlantInputs {
  double n_e_rpm = 1500;    // engine speed (exogenous)
  double u_delta_mg = 100;  // fuel per cycle and cylinder (exogenous)
  double u_egr_pct = 0;     // EGR valve, % open
  double u_vgt_pct = 50;    // VGT, % open
};

// Signals at a sample instant.
struct PlantOutputs {
  double p_im_Pa = 0, x_egr = 0;  // the controlled states of the LPV model
  double p_em_Pa = 0, W_c_kg_s = 0, W_egr_kg_s = 0, lambda_O = 0, omega_t_rad_s = 0, M_e_Nm = 0;
};

class Plant {
 public:
  virtual ~Plant() = default;
  // Starts from the steady state for `u` (or the closest the model reaches).
  virtual void reset(const PlantInputs& u) = 0;
  // Holds `u` for one sample of `dt_s` seconds and returns the outputs at its end.
  virtual PlantOutputs step(const PlantInputs& u, double dt_s) = 0;
  virtual PlantOutputs outputs() const = 0;
  // A fresh, independent copy (one per thread for parallel grid builds).
  virtual std::unique_ptr<Plant> clone() const = 0;
};

// Steady states: the equilibrium for constant inputs. `converged` false if none was found.
struct SteadyState {
  bool converged = false;
  PlantOutputs y;
};

class SteadyStateModel {
 public:
  virtual ~SteadyStateModel() = default;
  virtual SteadyState steady(const PlantInputs& u) const = 0;
};

}  // namespace empc::grids
