// The dense QP solver on condensed MPC problems like the project's online MPC: small horizons
// against the exact solver, the full horizon (101 variables, 401 rows) by KKT and by warm-start
// consistency along a closed-loop-like sequence of initial states.
#include <gtest/gtest.h>

#include <random>

#include "mpqp/exact_qp.hpp"
#include "mpqp/qp_dense.hpp"
#include "qp_mpc_like.hpp"

using namespace empc::mpqp;
using empc::mpqp::testing::mpc_like;

namespace {

// Initial states that drive the soft state limits (|x| <= 0.5) and the inputs to their bounds.
std::vector<Eigen::Vector2d> initial_states(int count, unsigned long long seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> nd(0.0, 1.0);
  std::vector<Eigen::Vector2d> xs;
  Eigen::Vector2d x(2.0, -1.5);
  for (int k = 0; k < count; ++k) {
    x = 0.9 * x + 0.4 * Eigen::Vector2d(nd(rng), nd(rng));
    xs.push_back(x);
  }
  return xs;
}

}  // namespace

TEST(QpMpc, ShortHorizonMatchesExact) {
  int checked = 0;
  for (double r : {1.0, 1e-2, 1e-4}) {
    const auto P = mpc_like(4, r, 11);
    const DenseQp qp(P.H, P.A);
    for (const auto& x0 : initial_states(6, 12)) {
      const QpResult res = qp.solve(P.g(x0), P.b(x0));
      const ExactQpResult ex = solve_qp_exact(P.H, P.g(x0), P.A, P.b(x0));
      ASSERT_EQ(res.status, QpStatus::Optimal);
      ASSERT_EQ(ex.status, QpStatus::Optimal);
      EXPECT_LT(std::abs(res.objective - ex.objective), 1e-9 * (1.0 + std::abs(ex.objective)))
          << "r " << r;
      EXPECT_LT(kkt_residual(P.H, P.g(x0), P.A, P.b(x0), res.z, res.lambda), 1e-9) << "r " << r;
      ++checked;
    }
  }
  EXPECT_EQ(checked, 18);
}

TEST(QpMpc, FullHorizonClosedLoopSequence) {
  const auto P = mpc_like(50, 1e-2, 21);
  const DenseQp qp(P.H, P.A);
  ASSERT_EQ(qp.n(), 101);
  ASSERT_EQ(qp.m(), 401);
  std::vector<int> previous;
  int active_rows = 0;
  for (const auto& x0 : initial_states(40, 22)) {
    const Eigen::VectorXd g = P.g(x0), b = P.b(x0);
    const QpResult cold = qp.solve(g, b);
    ASSERT_EQ(cold.status, QpStatus::Optimal);
    EXPECT_LT(kkt_residual(P.H, g, P.A, b, cold.z, cold.lambda), 1e-9);
    // Warm from the previous step's working set, as the online MPC runs.
    const QpResult warm = qp.solve(g, b, previous);
    ASSERT_EQ(warm.status, QpStatus::Optimal);
    EXPECT_LT(std::abs(warm.objective - cold.objective), 1e-9 * (1.0 + std::abs(cold.objective)));
    EXPECT_LT(kkt_residual(P.H, g, P.A, b, warm.z, warm.lambda), 1e-9);
    // Warm from its own working set: done at once.
    const QpResult again = qp.solve(g, b, cold.active);
    EXPECT_EQ(again.iterations, 0);
    EXPECT_LT((again.z - cold.z).lpNorm<Eigen::Infinity>(), 1e-10);
    previous = warm.active;
    active_rows += static_cast<int>(cold.active.size());
  }
  EXPECT_GT(active_rows, 40);  // the sequence does exercise the constraints
}
