#pragma once
// Condensing a linear MPC into the canonical mpQP: the shared machinery of the FB and FF
// formulations. The prediction state s starts at theta (s_0 = theta), evolves as
// s_(j+1) = Phi s_j + Gamma v_j with the step input v_j = T_j w (w = blocked moves), and the
// cost is sum_(j<N) s_j'Qs s_j + v_j'Rv v_j + s_N'Ps s_N + mu eps^2. The decision is z = [w; eps].
#include <Eigen/Dense>
#include <vector>

#include "mpqp/problem.hpp"

namespace empc::expl {

struct LinearMpcSpec {
  Eigen::MatrixXd Phi, Gamma, Qs, Rv, Ps;
  std::vector<Eigen::MatrixXd> T;  // N maps, nv x nw
  double mu = 1;
  // Hard input rows at the listed steps: Us s_j + Uv v_j <= Ub.
  Eigen::MatrixXd Us, Uv;
  Eigen::VectorXd Ub;
  std::vector<int> input_steps;
  // Soft state rows at the listed steps (1..N): Xs s_j <= Xb + Xscale eps.
  Eigen::MatrixXd Xs;
  Eigen::VectorXd Xb, Xscale;
  std::vector<int> state_steps;
  Eigen::VectorXd theta_lb, theta_ub;
};

struct Condensed {
  mpqp::Problem problem;  // rows: inputs (per input step), eps >= 0, states (per state step)
  Eigen::MatrixXd Y;      // cost = 1/2 z'Hz + theta'F'z + 1/2 theta'Y theta
};

Condensed condense(const LinearMpcSpec& spec);

}  // namespace empc::expl
