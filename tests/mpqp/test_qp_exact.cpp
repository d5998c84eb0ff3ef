// The CGAL wrapper itself on problems with a known answer, so that it can serve as the reference.
#include <gtest/gtest.h>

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
