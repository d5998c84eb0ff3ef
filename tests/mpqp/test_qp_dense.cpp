// The dense QP solver against CGAL's exact QP solver on seeded random problems, generic and
// degenerate (redundant rows, weakly active rows, more active rows than variables, equality-like
// pairs, single-point feasible sets) and infeasible ones.
#include <gtest/gtest.h>

#include <cmath>
#include <sstream>

#include "mpqp/exact_qp.hpp"
#include "mpqp/qp_dense.hpp"
#include "qp_random.hpp"

using namespace empc::mpqp;
using empc::mpqp::testing::QpGenerator;
using empc::mpqp::testing::RandomQp;

namespace {

constexpr double kTol = 1e-9;

::testing::AssertionResult matches_exact(const RandomQp& P, const QpResult& res) {
  const ExactQpResult ex = solve_qp_exact(P.H, P.g, P.A, P.b);
  std::ostringstream why;
  if (res.status != ex.status) {
    why << P.kind << ": status " << to_string(res.status) << ", exact " << to_string(ex.status);
    return ::testing::AssertionFailure() << why.str();
  }
  if (ex.status != QpStatus::Optimal) return ::testing::AssertionSuccess();
  const double rel = std::abs(res.objective - ex.objective) / (1.0 + std::abs(ex.objective));
  const KktResidual k = kkt_residuals(P.H, P.g, P.A, P.b, res.z, res.lambda);
  const double dz =
      (res.z - ex.z).lpNorm<Eigen::Infinity>() / (1.0 + ex.z.lpNorm<Eigen::Infinity>());
  if (rel > kTol || k.max() > kTol || dz > 1e-7) {
    why << P.kind << " n=" << P.H.rows() << " m=" << P.A.rows() << ": objective " << res.objective
        << " exact " << ex.objective << " (rel " << rel << "), kkt stat " << k.stationarity
        << " primal " << k.primal << " dual " << k.dual << " compl " << k.complementarity
        << ", |dz| " << dz << ", iterations " << res.iterations;
    return ::testing::AssertionFailure() << why.str();
  }
  return ::testing::AssertionSuccess();
}

// Runs `count` problems from `make`, reporting at most a few failures.
template <class Make>
void run_batch(int count, Make make) {
  int failures = 0;
  for (int t = 0; t < count && failures < 5; ++t) {
    const RandomQp P = make(t);
    const QpResult res = solve_qp(P.H, P.g, P.A, P.b);
    const auto ok = matches_exact(P, res);
    EXPECT_TRUE(ok) << "problem " << t;
    if (!ok) ++failures;
  }
}

}  // namespace

TEST(QpDense, GenericMatchesExact) {
  QpGenerator gen(101);
  run_batch(300, [&](int) { return gen.generic(gen.integer(1, 6), gen.integer(1, 20)); });
}

TEST(QpDense, DegenerateMatchesExact) {
  QpGenerator gen(202);
  run_batch(400, [&](int) { return gen.degenerate(gen.integer(1, 6), gen.integer(0, 12)); });
}

TEST(QpDense, InfeasibleDetected) {
  QpGenerator gen(303);
  run_batch(200, [&](int t) {
    return gen.infeasible(gen.integer(1, 6), gen.integer(0, 12), t % 2 == 0);
  });
}

TEST(QpDense, SinglePointFeasibleSet) {
  QpGenerator gen(404);
  run_batch(100, [&](int) { return gen.single_point(gen.integer(1, 6), gen.integer(0, 8)); });
}

TEST(QpDense, LargerProblemsMatchExact) {
  QpGenerator gen(505);
  run_batch(6, [&](int t) {
    return t % 2 == 0 ? gen.generic(20 + 2 * t, 60 + 5 * t) : gen.degenerate(12 + t, 30);
  });
}

TEST(QpDense, UnconstrainedAndEmpty) {
  const Eigen::Matrix2d H{{2, 1}, {1, 3}};
  const Eigen::Vector2d g(1, -2);
  const QpResult res = solve_qp(H, g, Eigen::MatrixXd(0, 2), Eigen::VectorXd(0));
  ASSERT_EQ(res.status, QpStatus::Optimal);
  EXPECT_LT((H * res.z + g).norm(), 1e-14);
  EXPECT_EQ(res.iterations, 0);
  EXPECT_TRUE(res.active.empty());
}

TEST(QpDense, ZeroRows) {
  const Eigen::Matrix2d H = Eigen::Matrix2d::Identity();
  const Eigen::Vector2d g(-1, -1);
  Eigen::MatrixXd A(2, 2);
  A << 0, 0, 1, 0;
  // 0 <= 1 holds, 0 <= -1 does not.
  EXPECT_EQ(solve_qp(H, g, A, Eigen::Vector2d(1, 0.5)).status, QpStatus::Optimal);
  EXPECT_EQ(solve_qp(H, g, A, Eigen::Vector2d(-1, 0.5)).status, QpStatus::Infeasible);
  const QpResult res = solve_qp(H, g, A, Eigen::Vector2d(1, 0.5));
  EXPECT_NEAR(res.z[0], 0.5, 1e-15);
  EXPECT_NEAR(res.z[1], 1.0, 1e-15);
  EXPECT_NEAR(res.lambda[1], 0.5, 1e-15);
}

TEST(QpDense, RejectsBadInput) {
  const Eigen::Matrix2d notpd{{1, 2}, {2, 1}};
  EXPECT_THROW(DenseQp(notpd, Eigen::MatrixXd::Identity(2, 2)), std::invalid_argument);
  EXPECT_THROW(DenseQp(Eigen::Matrix2d::Identity(), Eigen::MatrixXd::Identity(3, 3)),
               std::invalid_argument);
  const DenseQp qp(Eigen::Matrix2d::Identity(), Eigen::MatrixXd::Identity(2, 2));
  EXPECT_THROW(qp.solve(Eigen::Vector3d::Zero(), Eigen::Vector2d::Zero()), std::invalid_argument);
  EXPECT_THROW(qp.solve(Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero(), {2}), std::out_of_range);
}
