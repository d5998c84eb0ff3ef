// The dense LP (mpqp/dense_lp.hpp) against CGAL's exact LP solver on random small problems.
#include <CGAL/Gmpzf.h>
#include <CGAL/QP_functions.h>
#include <CGAL/QP_models.h>
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <random>

#include "mpqp/dense_lp.hpp"

using empc::mpqp::DenseLp;
using empc::mpqp::DenseLpStatus;

namespace {

struct Reference {
  bool feasible;
  double value;
};

// max c'x s.t. G x <= h, lb <= x <= ub, solved exactly (CGAL minimizes, so negate c).
Reference cgal_maximize(const Eigen::MatrixXd& G, const Eigen::VectorXd& h,
                        const Eigen::VectorXd& c, const Eigen::VectorXd& lb,
                        const Eigen::VectorXd& ub) {
  CGAL::Quadratic_program<double> lp(CGAL::SMALLER, true, 0, true, 0);
  for (int i = 0; i < G.rows(); ++i) {
    for (int j = 0; j < G.cols(); ++j) lp.set_a(j, i, G(i, j));
    lp.set_b(i, h(i));
  }
  for (int j = 0; j < G.cols(); ++j) {
    lp.set_l(j, true, lb(j));
    lp.set_u(j, true, ub(j));
    lp.set_c(j, -c(j));
  }
  const auto sol = CGAL::solve_linear_program(lp, CGAL::Gmpzf());
  if (sol.is_infeasible()) return {false, 0};
  return {true, -CGAL::to_double(sol.objective_value())};
}

}  // namespace

TEST(TreeLp, MatchesCgalOnRandomProblems) {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> normal;
  int feasible = 0, infeasible = 0;
  for (int trial = 0; trial < 400; ++trial) {
    const int n = 1 + static_cast<int>(rng() % 8), m = static_cast<int>(rng() % 30);
    Eigen::MatrixXd G(m, n);
    Eigen::VectorXd h(m), c(n), lb = -Eigen::VectorXd::Ones(n), ub = Eigen::VectorXd::Ones(n);
    for (int i = 0; i < m; ++i) {
      for (int j = 0; j < n; ++j) G(i, j) = normal(rng);
      G.row(i).normalize();
      // Mostly through the box; some rows far inside make small or empty sets.
      h(i) = 0.6 * normal(rng);
    }
    for (int j = 0; j < n; ++j) c(j) = normal(rng);
    // Degenerate rows: duplicates and rows through a common vertex.
    if (m > 2 && trial % 3 == 0) {
      G.row(1) = G.row(0);
      h(1) = h(0);
    }
    DenseLp lp;
    lp.reset(n, lb.data(), ub.data());
    for (int i = 0; i < m; ++i) {
      const Eigen::VectorXd row = G.row(i).transpose();
      lp.add_row(row.data(), h(i));
    }
    const auto got = lp.maximize(c.data());
    const Reference ref = cgal_maximize(G, h, c, lb, ub);
    ASSERT_NE(got.status, DenseLpStatus::failed) << "trial " << trial;
    ASSERT_EQ(got.status == DenseLpStatus::optimal, ref.feasible) << "trial " << trial;
    if (!ref.feasible) {
      ++infeasible;
      continue;
    }
    ++feasible;
    EXPECT_NEAR(got.value, ref.value, 1e-9) << "trial " << trial;
    // The returned point is feasible and attains the value.
    const Eigen::Map<const Eigen::VectorXd> x(lp.x().data(), n);
    EXPECT_NEAR(c.dot(x), got.value, 1e-9);
    if (m > 0) {
      EXPECT_LE((G * x - h).maxCoeff(), 1e-9);
    }
    EXPECT_LE((x - ub).maxCoeff(), 1e-9);
    EXPECT_LE((lb - x).maxCoeff(), 1e-9);
  }
  // Both outcomes occur, so both branches were exercised.
  EXPECT_GT(feasible, 50);
  EXPECT_GT(infeasible, 20);
}

TEST(TreeLp, ReusesRowsForSeveralObjectives) {
  // The triangle x >= 0, y >= 0, x + y <= 1 in the box [-5, 5]^2.
  DenseLp lp;
  const double lb[2] = {-5, -5}, ub[2] = {5, 5};
  lp.reset(2, lb, ub);
  const double r1[2] = {-1, 0}, r2[2] = {0, -1}, r3[2] = {1, 1};
  lp.add_row(r1, 0);
  lp.add_row(r2, 0);
  lp.add_row(r3, 1);
  const double c1[2] = {1, 2}, c2[2] = {-1, -1}, c3[2] = {1, -1};
  EXPECT_NEAR(lp.maximize(c1).value, 2.0, 1e-12);
  EXPECT_NEAR(lp.maximize(c2).value, 0.0, 1e-12);
  EXPECT_NEAR(lp.maximize(c3).value, 1.0, 1e-12);
  const double r4[2] = {1, 1};
  lp.add_row(r4, -0.5);  // now empty
  EXPECT_EQ(lp.maximize(c1).status, DenseLpStatus::infeasible);
}
