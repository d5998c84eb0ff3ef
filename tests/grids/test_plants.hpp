#pragma once
// Plants with known answers for the grids/ tests.
//
// LinearTestPlant: a discrete linear system in model units whose A depends on engine speed only,
//   x_(k+1) = x_op + A(n) (x_k - x_op) + B (u_k - u_op) + B_f (w_k - w_op),
// so eq. 1 holds exactly about every one of its steady states and identification must return
// A(n), B, B_f. Its lambda output is affine in (x, w), so the limit remapping must return that
// gradient. It is its own SteadyStateModel (closed-form equilibrium).
//
// SyntheticSteady: a smooth nonlinear steady-state map with a lambda-like smoke limit (lambda
// falls with EGR and fuel, rises with boost) for the calibration tests.
#include <Eigen/Dense>

#include "grids/plant.hpp"

namespace empc::grids::test {

class LinearTestPlant : public Plant, public SteadyStateModel {
 public:
  static Eigen::Matrix2d A_of(double n_e_rpm);
  static Eigen::Matrix2d B_true();
  static Eigen::Vector2d Bf_true();
  static Eigen::Vector2d lambda_grad() { return {1.5, -4.0}; }
  static double lambda_fuel() { return -0.012; }

  // Additive white measurement noise on (p_im bar, x_egr) of the given standard deviation.
  explicit LinearTestPlant(double noise_std = 0.0, unsigned seed = 1);

  void reset(const PlantInputs& u) override;
  PlantOutputs step(const PlantInputs& u, double dt_s) override;
  PlantOutputs outputs() const override;
  std::unique_ptr<Plant> clone() const override;
  SteadyState steady(const PlantInputs& u) const override;

  // Equilibrium state for constant inputs (model units).
  static Eigen::Vector2d equilibrium(const PlantInputs& u);
  static PlantOutputs outputs_of(const Eigen::Vector2d& x, const PlantInputs& u);

 private:
  double noise_std_;
  unsigned seed_;
  mutable unsigned long long rng_state_;  // noise is drawn on every outputs() call
  Eigen::Vector2d x_{1.2, 0.1};
  PlantInputs last_;
  double noise() const;
};

class SyntheticSteady : public SteadyStateModel {
 public:
  SteadyState steady(const PlantInputs& u) const override;
};

}  // namespace empc::grids::test
