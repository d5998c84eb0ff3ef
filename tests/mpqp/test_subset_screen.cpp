// The tight-subset search's screen (mpqp/subset_screen.hpp) against the test it stands in for:
// a column-pivoted QR of the candidate's unit rows, full rank, least-squares residual and
// multipliers within the tolerance. Wherever the screen decides, it must decide as the QR does.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "mpqp/subset_screen.hpp"

using empc::mpqp::SubsetScreen;

namespace {

// The solver's QR test (solver.cpp, Explorer::qr_test).
bool qr_test(const Eigen::MatrixXd& U, const std::vector<int>& c, const Eigen::VectorXd& r,
             double tol) {
  Eigen::MatrixXd At(U.rows(), static_cast<Eigen::Index>(c.size()));
  for (std::size_t j = 0; j < c.size(); ++j) At.col(static_cast<Eigen::Index>(j)) = U.col(c[j]);
  const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(At);
  if (qr.rank() < static_cast<Eigen::Index>(c.size())) return false;
  const Eigen::VectorXd lam = qr.solve(r);
  return !((At * lam - r).norm() > tol || lam.minCoeff() < -tol);
}

// Unit columns in R^n: random ones, exact duplicates and near-parallel siblings (1e-9..1e-3
// apart), the kinds the tracking MPC's tight rows have.
Eigen::MatrixXd columns(int n, int m, std::mt19937_64& rng) {
  std::normal_distribution<double> g;
  std::uniform_real_distribution<double> e(-9.0, -3.0);
  Eigen::MatrixXd U(n, m);
  for (int i = 0; i < m; ++i) {
    Eigen::VectorXd v(n);
    for (int l = 0; l < n; ++l) v(l) = g(rng);
    if (i >= 2 && i % 3 == 0) v = U.col(i - 1) + (i % 2 ? 0.0 : std::pow(10.0, e(rng))) * v;
    U.col(i) = v.normalized();
  }
  return U;
}

}  // namespace

TEST(SubsetScreen, DecidesAsTheQrWhereverItDecides) {
  std::mt19937_64 rng(7);
  long decided = 0, passed = 0, total = 0;
  for (int trial = 0; trial < 60; ++trial) {
    const int n = 3 + trial % 7, m = n + 4;
    const Eigen::MatrixXd U = columns(n, m, rng);
    // r a combination of a few columns, with mixed signs in some trials: both verdicts occur.
    std::uniform_real_distribution<double> w(trial % 2 ? -0.2 : 0.1, 1.0);
    Eigen::VectorXd r = Eigen::VectorXd::Zero(n);
    for (int j = 0; j < std::min(3, n - 1); ++j) r += w(rng) * U.col((trial + 2 * j) % m);
    const double tol = 1e-7 * (1.0 + r.norm());
    SubsetScreen screen(U, r, tol);
    for (int size = 1; size <= n; ++size) {
      std::vector<char> pick(static_cast<std::size_t>(m), 0);
      std::fill(pick.begin(), pick.begin() + size, 1);
      do {
        std::vector<int> c;
        for (int j = 0; j < m; ++j)
          if (pick[static_cast<std::size_t>(j)]) c.push_back(j);
        const SubsetScreen::Verdict v = screen.test(c);
        ++total;
        if (v == SubsetScreen::Verdict::Unsure) continue;
        ++decided;
        const bool pass = v == SubsetScreen::Verdict::Pass;
        passed += pass;
        ASSERT_EQ(pass, qr_test(U, c, r, tol)) << "trial " << trial << ", size " << size;
      } while (std::prev_permutation(pick.begin(), pick.end()));
    }
  }
  // The screen is only worth having when it decides many candidates, including some passes
  // (here 47 %: a third of the columns are near-parallel siblings, against a few of the tracking
  // MPC's rows, where it decides 86 %).
  EXPECT_GT(decided, total / 3);
  EXPECT_GT(passed, 0);
}
