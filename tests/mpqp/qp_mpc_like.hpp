#pragma once
// Condensed MPC problems shaped like the project's: a stable 2-state, 2-input system over a
// horizon of N steps, input bounds (hard) and state bounds softened by one slack eps >= 0, cost
// sum x'Qx + u'Ru + mu eps^2. Decision z = [u_0 .. u_(N-1), eps]: n = 2N + 1, m = 8N + 1. The
// parameter is the initial state x0: g = F x0, b = b0 + B x0.
#include <Eigen/Dense>
#include <random>

namespace empc::mpqp::testing {

struct MpcLikeQp {
  Eigen::MatrixXd H, A, F, B;
  Eigen::VectorXd b0;
  Eigen::VectorXd g(const Eigen::Vector2d& x0) const { return F * x0; }
  Eigen::VectorXd b(const Eigen::Vector2d& x0) const { return b0 + B * x0; }
};

// r_weight sets the input weight relative to the state weight (small: worse conditioned H).
inline MpcLikeQp mpc_like(int N, double r_weight, unsigned long long seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  Eigen::Matrix2d Ad{{0.9 + 0.05 * U(rng), 0.1 * U(rng)}, {0.1 * U(rng), 0.85 + 0.1 * U(rng)}};
  Eigen::Matrix2d Bd{{0.1 + 0.05 * U(rng), 0.05 * U(rng)}, {0.05 * U(rng), 0.1 + 0.05 * U(rng)}};
  const int nu = 2 * N, n = nu + 1;
  // Prediction x_(j+1) = Phi_j x0 + sum_i G_ji u_i.
  Eigen::MatrixXd G = Eigen::MatrixXd::Zero(2 * N, nu), Phi(2 * N, 2);
  Eigen::Matrix2d Ap = Eigen::Matrix2d::Identity();
  for (int j = 0; j < N; ++j) {
    Ap = Ad * Ap;
    Phi.middleRows(2 * j, 2) = Ap;
    Eigen::Matrix2d M = Bd;
    for (int i = j; i >= 0; --i) {
      G.block(2 * j, 2 * i, 2, 2) = M;
      M = Ad * M;
    }
  }
  const double q = 10.0, mu = 1e3;
  MpcLikeQp P;
  P.H = Eigen::MatrixXd::Zero(n, n);
  P.H.topLeftCorner(nu, nu) =
      2.0 * (q * G.transpose() * G + r_weight * Eigen::MatrixXd::Identity(nu, nu));
  P.H(nu, nu) = 2.0 * mu;
  P.H = 0.5 * (P.H + P.H.transpose());
  P.F = Eigen::MatrixXd::Zero(n, 2);
  P.F.topRows(nu) = 2.0 * q * G.transpose() * Phi;
  // Rows: u <= 1, -u <= 1, x <= 0.5 + eps, -x <= 0.5 + eps, -eps <= 0.
  const int m = 8 * N + 1;
  P.A = Eigen::MatrixXd::Zero(m, n);
  P.b0 = Eigen::VectorXd::Zero(m);
  P.B = Eigen::MatrixXd::Zero(m, 2);
  P.A.block(0, 0, nu, nu).setIdentity();
  P.A.block(nu, 0, nu, nu) = -Eigen::MatrixXd::Identity(nu, nu);
  P.b0.head(2 * nu).setOnes();
  P.A.block(2 * nu, 0, 2 * N, nu) = G;
  P.A.block(2 * nu, nu, 2 * N, 1).setConstant(-1.0);
  P.b0.segment(2 * nu, 2 * N).setConstant(0.5);
  P.B.middleRows(2 * nu, 2 * N) = -Phi;
  P.A.block(2 * nu + 2 * N, 0, 2 * N, nu) = -G;
  P.A.block(2 * nu + 2 * N, nu, 2 * N, 1).setConstant(-1.0);
  P.b0.segment(2 * nu + 2 * N, 2 * N).setConstant(0.5);
  P.B.middleRows(2 * nu + 2 * N, 2 * N) = Phi;
  P.A(m - 1, nu) = -1.0;
  return P;
}

}  // namespace empc::mpqp::testing
