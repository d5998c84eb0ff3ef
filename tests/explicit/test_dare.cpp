#include <gtest/gtest.h>

#include "explicit/formulate/dare.hpp"

using empc::expl::solve_dare;

namespace {

// Reference: the Riccati difference iteration run to convergence (independent of the doubling).
Eigen::MatrixXd riccati_iteration(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                                  const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R) {
  Eigen::MatrixXd P = Q;
  for (int k = 0; k < 200000; ++k) {
    const Eigen::MatrixXd S = R + B.transpose() * P * B;
    const Eigen::MatrixXd Pn =
        A.transpose() * P * A - A.transpose() * P * B * S.ldlt().solve(B.transpose() * P * A) + Q;
    if ((Pn - P).cwiseAbs().maxCoeff() < 1e-14 * std::max(1.0, P.cwiseAbs().maxCoeff())) return Pn;
    P = Pn;
  }
  return P;
}

}  // namespace

TEST(Dare, MatchesRiccatiIterationOnTheRateBasedAugmentedSystem) {
  // The FB MPC's DARE: ([A 0; A I], [B; B], diag(0, Qe), R) with a stable 2x2 air-path-like A.
  Eigen::Matrix2d A{{0.92, 0.03}, {-0.05, 0.85}};
  Eigen::Matrix2d B{{0.02, -0.04}, {0.01, 0.005}};
  Eigen::MatrixXd Aext = Eigen::MatrixXd::Zero(4, 4), Bext(4, 2),
                  Qext = Eigen::MatrixXd::Zero(4, 4);
  Aext.topLeftCorner(2, 2) = A;
  Aext.bottomLeftCorner(2, 2) = A;
  Aext.bottomRightCorner(2, 2).setIdentity();
  Bext << B, B;
  Qext.bottomRightCorner(2, 2) = Eigen::Vector2d(4.0, 1.0).asDiagonal();
  const Eigen::Matrix2d R = Eigen::Vector2d(0.1, 0.2).asDiagonal();

  const auto res = solve_dare(Aext, Bext, Qext, R);
  ASSERT_TRUE(res.converged);
  EXPECT_LT(res.residual, 1e-11);
  const Eigen::MatrixXd Pref = riccati_iteration(Aext, Bext, Qext, R);
  EXPECT_LT((res.P - Pref).cwiseAbs().maxCoeff() / Pref.cwiseAbs().maxCoeff(), 1e-9);
  // Stabilizing: the closed loop A - BK has spectral radius below 1.
  const Eigen::MatrixXd Acl = Aext - Bext * res.K;
  EXPECT_LT(Acl.eigenvalues().cwiseAbs().maxCoeff(), 1.0);
}

TEST(Dare, ScalarCaseHasTheClosedForm) {
  // a = 2, b = 1, q = 1, r = 1:  P = a^2 P - a^2 P^2/(1+P) + 1  =>  P^2 - 4P - 1 = 0.
  const auto res = solve_dare(Eigen::MatrixXd::Constant(1, 1, 2.0), Eigen::MatrixXd::Ones(1, 1),
                              Eigen::MatrixXd::Ones(1, 1), Eigen::MatrixXd::Ones(1, 1));
  ASSERT_TRUE(res.converged);
  EXPECT_NEAR(res.P(0, 0), 2.0 + std::sqrt(5.0), 1e-12);
}
