#pragma once
// The engine as a sampled plant (grids::Plant): inputs held over each sample, outputs at the
// sample instant. The actuator dead times are a delay line of past commands: with piecewise
// constant commands, the delayed command is piecewise constant too, with breakpoints at the past
// command instants plus the dead time. Each sample is integrated piece by piece between those
// breakpoints, which makes the delays exact for any sample time.
//
// Input clamp (documented behaviour; the command line rejects out-of-range values instead):
// n_e to [n_e_min, n_e_max], u_delta to [0, u_delta_max] (0 is a fuel cut), u_egr and u_vgt to
// their ranges, all from the parameter file's "input_ranges". Non-finite inputs throw
// InputError. `last_inputs_clamped()` says whether the last call had to clamp.
#include <memory>
#include <vector>

#include "grids/plant.hpp"
#include "tools/engine/engine_integrator.hpp"
#include "tools/engine/engine_model.hpp"

namespace empc::engine {

struct PlantOptions {
  IntegratorTolerances tolerances;
};

class EnginePlant : public grids::Plant {
 public:
  explicit EnginePlant(EngineParameters p, PlantOptions options = {});
  // Loads the parameter file (default: the shipped one).
  static std::unique_ptr<EnginePlant> from_file(const std::filesystem::path& path = {});

  // grids::Plant
  void reset(const grids::PlantInputs& u) override;
  grids::PlantOutputs step(const grids::PlantInputs& u, double dt_s) override;
  grids::PlantOutputs outputs() const override;
  std::unique_ptr<grids::Plant> clone() const override;

  // Starts from a given state with the inputs' commands as their whole history.
  void reset_to_state(const State& x, const grids::PlantInputs& u);
  // Every signal at the current instant (as the last step's inputs produce them).
  Signals signals() const;
  const State& state() const { return x_; }
  double time() const { return t_; }
  const EngineModel& model() const { return model_; }
  long rhs_evaluations() const { return model_.rhs_evaluations(); }
  const Integrator& integrator() const { return integrator_; }
  bool last_inputs_clamped() const { return clamped_; }

  // The input clamp described above.
  grids::PlantInputs clamp_inputs(const grids::PlantInputs& u, bool* clamped = nullptr) const;

 private:
  struct Command {
    double t_start;
    double u_egr, u_vgt;
  };
  // The command active at time s on a channel with dead time `tau`.
  const Command& command_at(double s, double tau) const;
  ModelInputs delayed_inputs(double s, const grids::PlantInputs& u) const;

  EngineModel model_;
  Integrator integrator_;
  State x_{};
  double t_ = 0;
  grids::PlantInputs last_{};
  bool clamped_ = false;
  std::vector<Command> history_;
  std::vector<double> breaks_;
};

// The input clamp described above, as a free function.
grids::PlantInputs clamp_plant_inputs(const InputRanges& r, const grids::PlantInputs& u,
                                      bool* clamped = nullptr);

// Converts a signal set into the plant outputs the rest of empc uses.
grids::PlantOutputs to_outputs(const Signals& s);

}  // namespace empc::engine
