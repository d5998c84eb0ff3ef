#include "tools/engine/linearise.hpp"

#include <algorithm>
#include <cmath>

namespace empc::engine {

Eigen::Matrix<double, kStates, kStates> state_jacobian(const EngineModel& model, const State& x,
                                                       const ModelInputs& u) {
  Eigen::Matrix<double, kStates, kStates> J;
  for (int j = 0; j < kStates; ++j) {
    State xp = x, xm = x, fp, fm;
    const double h = 1e-6 * std::max(std::abs(x[j]), 1e-2);
    xp[j] += h;
    xm[j] -= h;
    model.derivatives(xp, u, fp);
    model.derivatives(xm, u, fm);
    for (int i = 0; i < kStates; ++i) J(i, j) = (fp[i] - fm[i]) / (2 * h);
  }
  return J;
}

Stiffness stiffness(const EngineModel& model, const State& x, const ModelInputs& u) {
  const Eigen::EigenSolver<Eigen::Matrix<double, kStates, kStates>> es(state_jacobian(model, x, u),
                                                                       false);
  Stiffness s;
  s.fastest = s.slowest = es.eigenvalues()(0);
  for (int i = 1; i < kStates; ++i) {
    const std::complex<double> l = es.eigenvalues()(i);
    if (l.real() < s.fastest.real()) s.fastest = l;
    if (std::abs(l.real()) < std::abs(s.slowest.real())) s.slowest = l;
  }
  return s;
}

}  // namespace empc::engine
