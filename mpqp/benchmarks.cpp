#include "mpqp/benchmarks.hpp"

#include <algorithm>
#include <cmath>
#include <random>

namespace empc::mpqp {

namespace {

// Terminal weight by iterating the Riccati recursion to its fixed point.
Eigen::MatrixXd dare(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& Q,
                     const Eigen::MatrixXd& R) {
  Eigen::MatrixXd P = Q;
  for (int it = 0; it < 100000; ++it) {
    const Eigen::MatrixXd S = R + B.transpose() * P * B;
    const Eigen::MatrixXd Pn =
        Q + A.transpose() * P * A - A.transpose() * P * B * S.ldlt().solve(B.transpose() * P * A);
    const double change = (Pn - P).cwiseAbs().maxCoeff();
    P = 0.5 * (Pn + Pn.transpose());
    if (change <= 1e-12 * (1.0 + P.cwiseAbs().maxCoeff())) break;
  }
  return P;
}

// Regulator MPC on x0: min sum_{j<N} x_j'Qx_j + u_j'Ru_j + x_N'Px_N, |u| <= umax, |x_j| <= xmax.
Problem regulator_mpc(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& Q,
                      const Eigen::MatrixXd& R, int N, double umax, double xmax, double box) {
  const int nx = static_cast<int>(A.rows()), nu = static_cast<int>(B.cols());
  const Eigen::MatrixXd P = dare(A, B, Q, R);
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
  const Eigen::Matrix2d A{{0.9, 0.02}, {-0.03, 0.85}};
  const Eigen::Matrix2d B{{0.004, -0.006}, {0.002, 0.001}};
  const Eigen::Matrix2d Qe = Eigen::Vector2d(10.0, 100.0).asDiagonal();
  const Eigen::Matrix2d R = Eigen::Vector2d(1e-3, 1e-3).asDiagonal();
  const double mu = 1e4;  // slack weight
  const Eigen::Vector2d u_min(0, 0), u_max(100, 100), x_min(0.9, 0.0), x_max(3.0, 0.5);
  // Move blocks: the input may change at these steps only (more resolution early on).
  const std::vector<int> all_starts{0, 2, 5, 10, 20, 35};
  std::vector<int> starts(all_starts.begin(), all_starts.begin() + blocks);
  // Augmented state w = [dx, e]: w+ = Aa w + Ba du; terminal weight from its DARE.
  Eigen::Matrix4d Aa = Eigen::Matrix4d::Zero();
  Aa.topLeftCorner(2, 2) = A;
  Aa.bottomLeftCorner(2, 2) = A;
  Aa.bottomRightCorner(2, 2) = Eigen::Matrix2d::Identity();
  Eigen::Matrix<double, 4, 2> Ba;
  Ba << B, B;
  Eigen::Matrix4d Qa = Eigen::Matrix4d::Zero();
  Qa.bottomRightCorner(2, 2) = Qe;
  const Eigen::MatrixXd Pterm = dare(Aa, Ba, Qa, R);
  // Decision z = [Delta_1..Delta_blocks (2 each), eps]; theta = [dx, e, x_prev, u_prev].
  const int n = 2 * blocks + 1, p = 8;
  // Track w_j = Tw_j theta + Sw_j z and x_j = Tx_j theta + Sx_j z by simulation of the maps.
  Eigen::MatrixXd Tw = Eigen::MatrixXd::Zero(4, p), Sw = Eigen::MatrixXd::Zero(4, n);
  Tw.block(0, 0, 4, 4).setIdentity();  // w_0 = [dx_k, e_k]
  // x_k = x_prev + dx_k
  Eigen::MatrixXd Tx = Eigen::MatrixXd::Zero(2, p), Sx = Eigen::MatrixXd::Zero(2, n);
  Tx.block(0, 4, 2, 2).setIdentity();
  Tx.block(0, 0, 2, 2) += Eigen::Matrix2d::Identity();
  Problem pb;
  pb.H = Eigen::MatrixXd::Zero(n, n);
  pb.F = Eigen::MatrixXd::Zero(n, p);
  pb.f = Eigen::VectorXd::Zero(n);
  std::vector<Eigen::RowVectorXd> Arows;
  std::vector<Eigen::RowVectorXd> Brows;
  std::vector<double> brows;
  auto add_row = [&](const Eigen::RowVectorXd& a, double b, const Eigen::RowVectorXd& Bt) {
    Arows.push_back(a);
    brows.push_back(b);
    Brows.push_back(Bt);
  };
  // Cost quadratic forms: z'Hz/2 + theta'F'z, from 1/2 ||.||^2 with the weights doubled.
  auto add_cost = [&](const Eigen::MatrixXd& Sz, const Eigen::MatrixXd& Tt,
                      const Eigen::MatrixXd& W) {
    pb.H += 2.0 * Sz.transpose() * W * Sz;
    pb.F += 2.0 * Sz.transpose() * W * Tt;
  };
  for (int j = 0; j < N; ++j) {
    // du_j: Delta_b at a block start, zero elsewhere.
    Eigen::MatrixXd Du = Eigen::MatrixXd::Zero(2, n);
    const auto it = std::find(starts.begin(), starts.end(), j);
    if (it != starts.end()) {
      const int bidx = static_cast<int>(it - starts.begin());
      Du.block(0, 2 * bidx, 2, 2).setIdentity();
      add_cost(Du, Eigen::MatrixXd::Zero(2, p), R);
      // u at this block: u_prev + sum of the moves so far, within limits (hard).
      Eigen::MatrixXd Su = Eigen::MatrixXd::Zero(2, n);
      for (int l = 0; l <= bidx; ++l) Su.block(0, 2 * l, 2, 2).setIdentity();
      for (int r = 0; r < 2; ++r) {
        Eigen::RowVectorXd Bt = Eigen::RowVectorXd::Zero(p);
        Bt(6 + r) = -1.0;  // u_prev + Su z <= u_max  ->  Su z <= u_max - u_prev
        add_row(Su.row(r), u_max(r), Bt);
        add_row(-Su.row(r), -u_min(r), -Bt);
      }
    }
    // w_{j+1} = Aa w_j + Ba du_j
    Tw = Aa * Tw;
    Sw = Aa * Sw + Ba * Du;
    // x_{j+1} = x_j + dx_{j+1}
    Tx += Tw.topRows(2);
    Sx += Sw.topRows(2);
    const Eigen::MatrixXd We = (j == N - 1) ? Pterm : Eigen::MatrixXd(Qa);
    add_cost(Sw, Tw, We);
    // Soft state limits: x_min - eps <= x_{j+1} <= x_max + eps, at the FB design's steps (and
    // the last): constraining all 50 steps quadruples m and the region count for no benefit.
    const int step = j + 1;
    const bool constrained =
        step == N || std::find(kStateSteps.begin(), kStateSteps.end(), step) != kStateSteps.end();
    for (int r = 0; r < 2 && constrained; ++r) {
      Eigen::RowVectorXd a = Sx.row(r);
      a(n - 1) = -1.0;
      add_row(a, x_max(r), -Tx.row(r));
      Eigen::RowVectorXd a2 = -Sx.row(r);
      a2(n - 1) = -1.0;
      add_row(a2, -x_min(r), Tx.row(r));
    }
  }
  pb.H(n - 1, n - 1) += 2.0 * mu;
  {
    Eigen::RowVectorXd a = Eigen::RowVectorXd::Zero(n);
    a(n - 1) = -1.0;  // eps >= 0
    add_row(a, 0.0, Eigen::RowVectorXd::Zero(p));
  }
  pb.H = 0.5 * (pb.H + pb.H.transpose());
  const int m = static_cast<int>(Arows.size());
  pb.A.resize(m, n);
  pb.B.resize(m, p);
  pb.b.resize(m);
  for (int i = 0; i < m; ++i) {
    pb.A.row(i) = Arows[i];
    pb.B.row(i) = Brows[i];
    pb.b(i) = brows[i];
  }
  pb.theta_lb.resize(p);
  pb.theta_ub.resize(p);
  pb.theta_lb << -0.05, -0.01, -0.5, -0.1, 1.0, 0.02, 0.0, 0.0;
  pb.theta_ub << 0.05, 0.01, 0.5, 0.1, 2.8, 0.45, 100.0, 100.0;
  pb.name =
      "rate-based 2x2 tracking, " + std::to_string(blocks) + " move blocks, N=" + std::to_string(N);
  return pb;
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
