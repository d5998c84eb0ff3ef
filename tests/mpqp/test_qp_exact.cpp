// The CGAL wrapper itself on problems with a known answer, so that it can serve as the reference.
#include <gtest/gtest.h>

#include <cmath>

#include "mpqp/exact_qp.hpp"

using namespace empc::mpqp;

TEST(QpExact, ProjectionOntoBox) {
  // min 1/2 ||z - c||^2 s.t. -1 <= z <= 1: z = clamp(c), lambda = |c - z| on the bound hit.
  const Eigen::Vector3d c(2.0, -0.25, -3.0);
  Eigen::MatrixXd A(6, 3);
  A << Eigen::Matrix3d::Identity(), -Eigen::Matrix3d::Identity();
  const Eigen::VectorXd b = Eigen::VectorXd::Ones(6);
  const ExactQpResult res = solve_qp_exact(Eigen::Matrix3d::Identity(), -c, A, b);
  ASSERT_EQ(res.status, QpStatus::Optimal);
  EXPECT_EQ(res.z, Eigen::Vector3d(1.0, -0.25, -1.0));
  EXPECT_DOUBLE_EQ(res.objective, 0.5 * (1.0 + 4.0) - 0.5 * c.squaredNorm());
  Eigen::VectorXd lambda(6);
  lambda << 1.0, 0.0, 0.0, 0.0, 0.0, 2.0;
  EXPECT_EQ(res.lambda, lambda);
}

TEST(QpExact, Infeasible) {
  Eigen::MatrixXd A(2, 1);
  A << 1, -1;
  const ExactQpResult res =
      solve_qp_exact(Eigen::MatrixXd::Identity(1, 1), Eigen::VectorXd::Zero(1), A,
                     Eigen::Vector2d(1.0, -1.0 - 1e-15));
  EXPECT_EQ(res.status, QpStatus::Infeasible);
}

TEST(QpExact, EqualityPairIsFeasible) {
  // z = 0.1 exactly as the double 0.1: the exact solver sees a one-point feasible set.
  Eigen::MatrixXd A(2, 1);
  A << 1, -1;
  const ExactQpResult res = solve_qp_exact(Eigen::MatrixXd::Identity(1, 1),
                                           Eigen::VectorXd::Zero(1), A, Eigen::Vector2d(0.1, -0.1));
  ASSERT_EQ(res.status, QpStatus::Optimal);
  EXPECT_EQ(res.z[0], 0.1);
}

TEST(QpExact, ParametricRightHandSideIsFormedExactly) {
  // A thin wedge: z2 <= 1 + eps z1 and z2 >= 1 + theta - eps z1, pushed to its tip (the cost
  // drives z1 down): z1 = theta / (2 eps). With theta = 2^-60 the double right-hand side
  // -1 - theta is -1, so a QP on it puts the tip at z1 = 0; formed exactly it is 2^-41.
  const double eps = std::ldexp(1.0, -20), theta = std::ldexp(1.0, -60);
  Eigen::MatrixXd A(2, 2), B(2, 1), F = Eigen::MatrixXd::Zero(2, 1);
  A << -eps, 1, -eps, -1;
  B << 0, -1;
  const Eigen::Vector2d b(1, -1), f(10, 0);
  const Eigen::VectorXd th = Eigen::VectorXd::Constant(1, theta);
  const ExactQpResult rounded = solve_qp_exact(Eigen::Matrix2d::Identity(), f, A, b + B * th);
  const ExactQpResult exact = solve_qp_exact_at(Eigen::Matrix2d::Identity(), f, F, A, b, B, th);
  ASSERT_EQ(rounded.status, QpStatus::Optimal);
  ASSERT_EQ(exact.status, QpStatus::Optimal);
  EXPECT_EQ(rounded.z[0], 0.0);
  EXPECT_NEAR(exact.z[0], std::ldexp(1.0, -41), 1e-6 * std::ldexp(1.0, -41));
  EXPECT_THROW(
      solve_qp_exact_at(Eigen::Matrix2d::Identity(), f, F, A, b, B, Eigen::VectorXd::Zero(2)),
      std::invalid_argument);
}
