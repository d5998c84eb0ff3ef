#pragma once
// Steady states of the engine model (grids::SteadyStateModel).
//
// With the inputs held, the actuator states equal their commands, and the equilibrium solves
// five balances in (p_im, p_em, X_Oim, X_Oem, omega_t): intake mass, exhaust mass, both oxygen
// balances and turbo power. A damped Newton method (finite-difference Jacobian in scaled
// variables, backtracking on the residual norm) solves them from a warm start; when it fails, the
// model is simulated from the start point (a few seconds at a time) and Newton restarts from
// there. A state counts as converged when the mass balances hold within 1e-9 relative
// (W_c + W_egr = W_ei, W_eo = W_t + W_egr) and the oxygen and power balances likewise.
#include <optional>

#include "grids/plant.hpp"
#include "tools/engine/engine_model.hpp"

namespace empc::engine {

struct SteadyResult {
  bool converged = false;
  State x{};
  Signals s{};
  double mass_balance_intake = 0;   // |W_c + W_egr - W_ei| / W_ei
  double mass_balance_exhaust = 0;  // |W_eo - W_t - W_egr| / W_eo
  double max_residual = 0;          // the largest of all five scaled balances
  int newton_iterations = 0;
  double simulated_seconds = 0;  // time spent in the simulation fallback
};

class EngineSteadyState : public grids::SteadyStateModel {
 public:
  explicit EngineSteadyState(EngineParameters p);
  static std::unique_ptr<EngineSteadyState> from_file(const std::filesystem::path& path = {});

  // grids::SteadyStateModel. Inputs are clamped as EnginePlant clamps them.
  grids::SteadyState steady(const grids::PlantInputs& u) const override;

  // The full result; `guess` (a nearby equilibrium) speeds it up and is tried first.
  SteadyResult solve(const grids::PlantInputs& u, const std::optional<State>& guess = {}) const;

  const EngineModel& model() const { return model_; }

 private:
  EngineModel model_;
};

}  // namespace empc::engine
