#pragma once
// The model's Jacobian d(dx/dt)/dx by central differences, and its eigenvalues: the evidence for
// how stiff the model is (tools/engine/engine_integrator.hpp chooses the stepper from this).
#include <Eigen/Dense>
#include <complex>

#include "tools/engine/engine_model.hpp"

namespace empc::engine {

Eigen::Matrix<double, kStates, kStates> state_jacobian(const EngineModel& model, const State& x,
                                                       const ModelInputs& u);

// The eigenvalue with the most negative real part, and the slowest (closest to zero).
struct Stiffness {
  std::complex<double> fastest, slowest;
  double ratio() const {
    // a zero slowest eigenvalue (an integrator) gives a huge ratio, not a division by zero
    constexpr double kZeroGuard = 1e-300;
    return std::abs(fastest.real()) / std::max(kZeroGuard, std::abs(slowest.real()));
  }
};
Stiffness stiffness(const EngineModel& model, const State& x, const ModelInputs& u);

}  // namespace empc::engine
