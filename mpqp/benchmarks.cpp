#include "mpqp/benchmarks.hpp"

#include <algorithm>
#include <cmath>
#include <random>

#include "mpqp/airpath_mpc.hpp"
#include "mpqp/dare.hpp"

namespace empc::mpqp {

namespace {

// Regulator MPC on x0: min sum_{j<N} x_j'Qx_j + u_j'Ru_j + x_N'Px_N, |u| <= umax, |x_j| <= xmax.
Problem regulator_mpc(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& Q,
                      const Eigen::MatrixXd& R, int N, double umax, double xmax, double box) {
  const int nx = static_cast<int>(A.rows()), nu = static_cast<int>(B.cols());
  const Eigen::MatrixXd P = riccati_fixed_point(A, B, Q, R);
  // x_j = T_j x0 + S_j U
  Eigen::MatrixXd T(nx * N, nx), S = Eigen::MatrixXd::Zero(nx * N, nu * N);
  Eigen::MatrixXd Ap = Eigen::MatrixXd::Identity(nx, nx);
  for (int j = 1; j <= N; ++j) {
    Ap = A * Ap;
    T.block((j - 1) * nx, 0, nx, nx) = Ap;
    for (int i = 0; i < j; ++i) {
      Eigen::MatrixXd Aji = Eigen::MatrixXd::Identity(nx, nx);
      for (int r = 0; r < j - 1 - i; ++r) Aji = A * Aji;
      S.block((j - 1) * nx, i * nu, nx, nu) = Aji * B;
    }
  }
  Eigen::MatrixXd Qb = Eigen::MatrixXd::Zero(nx * N, nx * N);
  for (int j = 0; j < N; ++j) Qb.block(j * nx, j * nx, nx, nx) = (j == N - 1) ? P : Q;
  Eigen::MatrixXd Rb = Eigen::MatrixXd::Zero(nu * N, nu * N);
  for (int j = 0; j < N; ++j) Rb.block(j * nu, j * nu, nu, nu) = R;
  Problem pb;
  pb.H = 2.0 * (S.transpose() * Qb * S + Rb);
  pb.H = 0.5 * (pb.H + pb.H.transpose());
  pb.f = Eigen::VectorXd::Zero(nu * N);
  pb.F = 2.0 * S.transpose() * Qb * T;
  const int n = nu * N, mu = 2 * n, mx = 2 * nx * N;
  pb.A.resize(mu + mx, n);
  pb.b.resize(mu + mx);
  pb.B = Eigen::MatrixXd::Zero(mu + mx, nx);
  pb.A.topRows(n) = Eigen::MatrixXd::Identity(n, n);
  pb.A.middleRows(n, n) = -Eigen::MatrixXd::Identity(n, n);
  pb.b.head(mu).setConstant(umax);
  pb.A.middleRows(mu, nx * N) = S;
  pb.B.middleRows(mu, nx * N) = -T;
  pb.A.bottomRows(nx * N) = -S;
  pb.B.bottomRows(nx * N) = T;
  pb.b.tail(mx).setConstant(xmax);
  pb.theta_lb = Eigen::VectorXd::Constant(nx, -box);
  pb.theta_ub = Eigen::VectorXd::Constant(nx, box);
  return pb;
}

}  // namespace

Problem double_integrator_mpc(int N) {
  const Eigen::Matrix2d A{{1, 1}, {0, 1}};
  const Eigen::Vector2d B(0.5, 1);
  Problem pb = regulator_mpc(A, B, Eigen::Matrix2d::Identity(), Eigen::MatrixXd::Identity(1, 1), N,
                             1.0, 10.0, 10.0);
  pb.name = "double integrator N=" + std::to_string(N);
  return pb;
}

Problem random_stable_mpc(int nx, int nu, int N, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g;
  std::uniform_real_distribution<double> rad(0.5, 0.95);
  Eigen::MatrixXd M(nx, nx), B(nx, nu);
  for (int i = 0; i < nx; ++i)
    for (int j = 0; j < nx; ++j) M(i, j) = g(rng);
  for (int i = 0; i < nx; ++i)
    for (int j = 0; j < nu; ++j) B(i, j) = g(rng);
  // Scale a random matrix to a random spectral radius below one.
  const double rho = Eigen::EigenSolver<Eigen::MatrixXd>(M).eigenvalues().cwiseAbs().maxCoeff();
  const Eigen::MatrixXd A = M * (rad(rng) / rho);
  Problem pb = regulator_mpc(A, B, Eigen::MatrixXd::Identity(nx, nx),
                             Eigen::MatrixXd::Identity(nu, nu), N, 1.0, 5.0, 4.0);
  pb.name = "random nx=" + std::to_string(nx) + " nu=" + std::to_string(nu) +
            " N=" + std::to_string(N) + " seed=" + std::to_string(seed);
  return pb;
}

namespace {
const std::vector<int> kStateSteps{1, 2, 5, 10, 25, 50};
}  // namespace

Problem rate_tracking_mpc(int blocks, int N) {
  AirpathMpc mpc;
  mpc.A << 0.9, 0.02, -0.03, 0.85;
  mpc.B << 0.004, -0.006, 0.002, 0.001;
  mpc.qe << 10.0, 100.0;
  mpc.r << 1e-3, 1e-3;
  mpc.mu = 1e4;
  mpc.N = N;
  // Move blocks: the input may change at these steps only (more resolution early on).
  const std::vector<int> all_starts{0, 2, 5, 10, 20, 35};
  mpc.starts.assign(all_starts.begin(), all_starts.begin() + blocks);
  mpc.u_min << 0, 0;
  mpc.u_max << 100, 100;
  mpc.C.resize(4, 2);
  mpc.C << 1, 0, -1, 0, 0, 1, 0, -1;
  mpc.d.resize(4);
  mpc.d << 3.0, -0.9, 0.5, 0.0;
  mpc.slack_scale = Eigen::VectorXd::Ones(4);
  // Soft state limits at the FB design's steps (and the last): constraining all 50 steps
  // quadruples m and the region count for no benefit.
  for (int step = 1; step <= N; ++step)
    if (step == N || std::find(kStateSteps.begin(), kStateSteps.end(), step) != kStateSteps.end()) {
      mpc.state_steps.push_back(step);
      mpc.hard.push_back(0);
    }
  mpc.theta_lb.resize(8);
  mpc.theta_ub.resize(8);
  mpc.theta_lb << -0.05, -0.01, -0.5, -0.1, 1.0, 0.02, 0.0, 0.0;
  mpc.theta_ub << 0.05, 0.01, 0.5, 0.1, 2.8, 0.45, 100.0, 100.0;
  mpc.name =
      "rate-based 2x2 tracking, " + std::to_string(blocks) + " move blocks, N=" + std::to_string(N);
  return condense_airpath(mpc);
}

std::vector<BenchmarkCase> benchmark_set(bool quick) {
  std::vector<BenchmarkCase> set;
  for (int N = 2; N <= 20; N += (quick ? 4 : 1))
    set.push_back({"double integrator", double_integrator_mpc(N)});
  std::uint64_t seed = 1;
  for (int nx = 2; nx <= 4; ++nx)
    for (int nu = 1; nu <= 2; ++nu)
      for (int N = 3; N <= 8; N += (quick ? 5 : 1)) {
        if (quick && nx == 3) continue;
        set.push_back({"random", random_stable_mpc(nx, nu, N, seed++)});
      }
  for (int blocks = 2; blocks <= (quick ? 2 : 5); ++blocks)
    set.push_back({"rate-based", rate_tracking_mpc(blocks)});
  return set;
}

}  // namespace empc::mpqp
