// The exact LP's fast path (mpqp/exact_lp_certificate.hpp) must give CGAL's answer whenever it
// gives one: on random polytopes in the unit box with thresholds far from, near and exactly at
// the maximum, and on sets it must leave to the solver (empty, flat).
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "mpqp/exact_lp.hpp"
#include "mpqp/exact_lp_certificate.hpp"

using namespace empc::mpqp;

namespace {

struct Lp {
  Eigen::MatrixXd A;
  Eigen::VectorXd b;
  std::vector<int> rows;
};

// m random unit rows through points near the origin, then the box [-1, 1]^p as rows.
Lp random_lp(std::mt19937& rng, int p, int m) {
  std::normal_distribution<double> g(0.0, 1.0);
  std::uniform_real_distribution<double> u(0.05, 0.8);
  Lp lp{Eigen::MatrixXd(m + 2 * p, p), Eigen::VectorXd(m + 2 * p), {}};
  for (int i = 0; i < m; ++i) {
    Eigen::VectorXd a(p);
    for (int j = 0; j < p; ++j) a(j) = g(rng);
    lp.A.row(i) = a.normalized();
    lp.b(i) = u(rng);
  }
  for (int j = 0; j < p; ++j)
    for (int s = 0; s < 2; ++s) {
      lp.A.row(m + 2 * j + s).setZero();
      lp.A(m + 2 * j + s, j) = s == 0 ? 1.0 : -1.0;
      lp.b(m + 2 * j + s) = 1.0;
    }
  for (int i = 0; i < m + 2 * p; ++i) lp.rows.push_back(i);
  return lp;
}

// The maximum of c'x, found by the solver's own bisection on rhs (a few exact calls).
double approximate_max(const Lp& lp, const Eigen::VectorXd& c) {
  double lo = -10, hi = 10;
  for (int k = 0; k < 30; ++k) {
    const double mid = 0.5 * (lo + hi);
    (exact_max_compare_solver(lp.A, lp.b, lp.rows, c, mid) == ExactLpAnswer::Above ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

}  // namespace

TEST(ExactLpCertificate, AgreesWithTheSolverOnRandomPolytopes) {
  std::mt19937 rng(17);
  std::normal_distribution<double> g(0.0, 1.0);
  int answered = 0, asked = 0;
  for (int trial = 0; trial < 40; ++trial) {
    const int p = 2 + trial % 7, m = 3 + trial % 11;
    const Lp lp = random_lp(rng, p, m);
    Eigen::VectorXd c(p);
    for (int j = 0; j < p; ++j) c(j) = g(rng);
    const double top = approximate_max(lp, c);
    for (double offset : {-0.5, -1e-3, -1e-9, -1e-13, 0.0, 1e-13, 1e-9, 1e-3, 0.5}) {
      const double rhs = top + offset;
      const ExactLpAnswer exact = exact_max_compare_solver(lp.A, lp.b, lp.rows, c, rhs);
      const auto fast = certified_max_compare(lp.A, lp.b, lp.rows, c, rhs);
      ++asked;
      if (!fast) continue;
      ++answered;
      EXPECT_EQ(static_cast<int>(*fast), static_cast<int>(exact))
          << "trial " << trial << " offset " << offset;
    }
  }
  // Far from the threshold it answers (else the fast path is dead code and the trees slow).
  EXPECT_GT(answered, asked / 2);
}

TEST(ExactLpCertificate, AtTheThresholdExactly) {
  // The box [-1, 1]^2: max x_0 is 1 exactly, reached on a face.
  const Lp lp = [] {
    std::mt19937 rng(1);
    return random_lp(rng, 2, 0);
  }();
  const Eigen::VectorXd c = Eigen::VectorXd::Unit(2, 0);
  EXPECT_EQ(certified_max_compare(lp.A, lp.b, lp.rows, c, 1.0), ExactLpAnswer::AtMost);
  EXPECT_EQ(certified_max_compare(lp.A, lp.b, lp.rows, c, std::nextafter(1.0, 0.0)),
            ExactLpAnswer::Above);
  EXPECT_EQ(exact_max_compare(lp.A, lp.b, lp.rows, c, 1.0), ExactLpAnswer::AtMost);
}

TEST(ExactLpCertificate, LeavesEmptyAndFlatSetsToTheSolver) {
  std::mt19937 rng(2);
  Lp lp = random_lp(rng, 3, 0);
  const Eigen::VectorXd c = Eigen::VectorXd::Unit(3, 1);
  // x_0 >= 0.5 and x_0 <= 0.25: empty.
  lp.b(0) = 0.25;
  lp.b(1) = -0.5;
  EXPECT_FALSE(certified_max_compare(lp.A, lp.b, lp.rows, c, 0.0).has_value());
  EXPECT_EQ(exact_max_compare(lp.A, lp.b, lp.rows, c, 0.0), ExactLpAnswer::Infeasible);
  // x_0 = 0.25 exactly: flat, no interior point.
  lp.b(1) = -0.25;
  EXPECT_FALSE(certified_max_compare(lp.A, lp.b, lp.rows, c, 0.5).has_value());
  EXPECT_EQ(exact_max_compare(lp.A, lp.b, lp.rows, c, 0.5), ExactLpAnswer::Above);
}
