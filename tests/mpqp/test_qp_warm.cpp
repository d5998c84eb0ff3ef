// Warm starts: from the optimal working set the solver must stop at once with the same answer;
// from a wrong one it must still reach the optimum (checked against a cold solve and KKT).
#include <gtest/gtest.h>

#include <algorithm>

#include "mpqp/qp_dense.hpp"
#include "qp_random.hpp"

using namespace empc::mpqp;
using empc::mpqp::testing::QpGenerator;
using empc::mpqp::testing::RandomQp;

namespace {

RandomQp draw(QpGenerator& gen, int t) {
  switch (t % 3) {
    case 0:
      return gen.generic(gen.integer(1, 12), gen.integer(1, 40));
    case 1:
      return gen.degenerate(gen.integer(1, 10), gen.integer(0, 30));
    default:
      return gen.generic(gen.integer(20, 40), gen.integer(40, 120));
  }
}

}  // namespace

TEST(QpWarm, OptimalWorkingSetNeedsNoIteration) {
  QpGenerator gen(606);
  for (int t = 0; t < 300; ++t) {
    const RandomQp P = draw(gen, t);
    const DenseQp qp(P.H, P.A);
    const QpResult cold = qp.solve(P.g, P.b);
    ASSERT_EQ(cold.status, QpStatus::Optimal) << t;
    const QpResult warm = qp.solve(P.g, P.b, cold.active);
    ASSERT_EQ(warm.status, QpStatus::Optimal) << t;
    EXPECT_EQ(warm.iterations, 0) << t;
    EXPECT_EQ(warm.active, cold.active) << t;
    const double scale = 1.0 + cold.z.lpNorm<Eigen::Infinity>();
    EXPECT_LT((warm.z - cold.z).lpNorm<Eigen::Infinity>(), 1e-11 * scale) << t;
    EXPECT_LT(kkt_residual(P.H, P.g, P.A, P.b, warm.z, warm.lambda), 1e-9) << t;
  }
}

TEST(QpWarm, WrongWorkingSetStillConverges) {
  QpGenerator gen(707);
  for (int t = 0; t < 300; ++t) {
    const RandomQp P = draw(gen, t);
    const DenseQp qp(P.H, P.A);
    const QpResult cold = qp.solve(P.g, P.b);
    ASSERT_EQ(cold.status, QpStatus::Optimal) << t;
    // A random subset of rows, more than n at times, with the optimal set's rows mixed in or not.
    std::vector<int> wrong;
    const int m = static_cast<int>(P.A.rows());
    const int count = gen.integer(1, std::min<int>(m, static_cast<int>(P.H.rows()) + 3));
    for (int j = 0; j < count; ++j) wrong.push_back(gen.integer(0, m - 1));
    if (gen.chance(0.5))
      for (int i : cold.active)
        if (gen.chance(0.5)) wrong.push_back(i);
    const QpResult warm = qp.solve(P.g, P.b, wrong);
    ASSERT_EQ(warm.status, QpStatus::Optimal) << t;
    EXPECT_LT(std::abs(warm.objective - cold.objective), 1e-9 * (1.0 + std::abs(cold.objective)))
        << t;
    EXPECT_LT(kkt_residual(P.H, P.g, P.A, P.b, warm.z, warm.lambda), 1e-9) << t;
  }
}

TEST(QpWarm, InfeasibleWithWarmStart) {
  QpGenerator gen(808);
  for (int t = 0; t < 100; ++t) {
    const RandomQp P = gen.infeasible(gen.integer(1, 8), gen.integer(0, 20), t % 2 == 0);
    const DenseQp qp(P.H, P.A);
    std::vector<int> warm;
    for (int i = 0; i < P.A.rows(); ++i)
      if (gen.chance(0.3)) warm.push_back(i);
    EXPECT_EQ(qp.solve(P.g, P.b, warm).status, QpStatus::Infeasible) << t;
  }
}
