// The dense LP (mpqp/dense_lp.hpp) against CGAL's exact LP solver: random small problems,
// degenerate ones (many rows through a vertex, repeated rows and box faces, thin slabs, tiny
// entries), and a cell of the whole-grid compile where it once stopped short of the maximum.
#include <CGAL/Gmpzf.h>
#include <CGAL/QP_functions.h>
#include <CGAL/QP_models.h>
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <numeric>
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

namespace {

// A cell of the whole-grid compile (8 parameters, 16 rows in the unit box, Chebyshev radius
// 2.1e-9: a long sliver ending at a corner of the box, whose faces it repeats as rows) where the
// dense LP stopped at a vertex 0.011 below the maximum: in a tie of zero steps it pivoted on an
// entry of 7.6e-9, and the dictionary's reduced costs were lost (found by the one-lp
// experiment's shadow run, which refereed 1 139 disagreements above 1e-6 by CGAL).
struct StoppedCase {
  Eigen::MatrixXd G = Eigen::MatrixXd(16, 8);
  Eigen::VectorXd h = Eigen::VectorXd(16), c = Eigen::VectorXd(8);
  StoppedCase() {
    G << 0.26657567103846813, -0.96215463533020906, -2.0699297694080263e-05,
        -1.5914967760741116e-05, 0.056245074739034125, -0.0056886034170247944, 0, 0,
        0.24251143815689938, -0.9682782918306011, -2.0164313906185078e-05, 3.7467774933460743e-05,
        0.059905268251713953, -0.0060587917889761743, 0, 0, -0.26546090653433141,
        0.96245269207162498, 2.0674721056002974e-05, 1.3434000540613131e-05, -0.056415998171651133,
        0.0057058889257213174, 0, 0, 0.42155554411047658, -0.90619712728768154, 0, 0,
        0.032491382610572099, -0.0032861638606474092, 0, 0.0055857773324792803,
        -0.22556141913123326, 0.97221828382640196, 0, 0, -0.062169769481522794,
        0.0062878225941817847, -0.0030063005152897444, 0, -0.058224189478855375,
        0.016842464973551755, 0, 0, -0.99816124574897847, 0.00063452186142480831, 0, 0, 0, 0, 1, 0,
        0, 0, 0, 0, 0, 0, -1, 0, 0, 0, 0, 0, 0, 0, 0, 1, 0, 0, 0, 0, 0, 0, 0, -1, 0, 0, 0, 0, 0, 0,
        0, 0, 1, 0, 0, 0, 0, 0, 0, 0, 0, 1, 0, 0, 0, 0, 0, 0, 0, -1, 0, 0, 0, 0, 0, 0, 0, 0, 1, 0,
        0, 0, 0, 0, 0, 0, 0, -1, -0.22556141913123326, 0.97221828382640196, -0, -0,
        -0.062169769481522801, 0.0062878225941817838, -0.0030063005152897448, -0;
    h << 0.0013521262825748482, 0.0014340849935314361, -0.0013559655219038307,
        0.0063658528107904747, 0.001513685896636522, -0.72499910122035027, 1, 1,
        0.99999999999999989, 1, 1.0000000000000002, 1, 1, 1, 1, 0.0015136858966365149;
    c << -0.45371910202246757, -0.26041181277742653, 0.0055484868126387905, -0.021123620859428493,
        0, 0, 0.85183253180832141, -0.015133040500919293;
  }
};

// The dense LP's answer on G x <= h in the box [-1, 1]^n (failed: NaN).
double dense_maximize(const Eigen::MatrixXd& G, const Eigen::VectorXd& h,
                      const Eigen::VectorXd& c) {
  const int n = static_cast<int>(G.cols());
  const Eigen::VectorXd lb = -Eigen::VectorXd::Ones(n), ub = Eigen::VectorXd::Ones(n);
  DenseLp lp;
  lp.reset(n, lb.data(), ub.data());
  for (int i = 0; i < G.rows(); ++i) {
    const Eigen::VectorXd row = G.row(i).transpose();
    lp.add_row(row.data(), h(i));
  }
  const auto res = lp.maximize(c.data());
  return res.status == DenseLpStatus::optimal ? res.value : std::nan("");
}

Reference exact_maximize(const Eigen::MatrixXd& G, const Eigen::VectorXd& h,
                         const Eigen::VectorXd& c) {
  const auto n = G.cols();
  return cgal_maximize(G, h, c, -Eigen::VectorXd::Ones(n), Eigen::VectorXd::Ones(n));
}

// A random objective: a unit one (a bounding-box LP) one time in three.
Eigen::VectorXd random_objective(std::mt19937_64& rng, int n) {
  std::normal_distribution<double> normal;
  Eigen::VectorXd c = Eigen::VectorXd::Zero(n);
  if (rng() % 3 == 0)
    c(static_cast<int>(rng() % n)) = rng() % 2 ? 1.0 : -1.0;
  else
    for (int j = 0; j < n; ++j) c(j) = normal(rng);
  return c;
}

// Largest allowed gap to the exact maximum on cells with a ball of radius 1e-6 or more inside
// (seen: 1e-12). On the stopped cell, a sliver 2.1e-9 thin, vertices of nearly parallel rows lie
// within 1e-8 of each other in value and double rounding cannot tell them apart (seen: 2.6e-8 of
// random objectives; the tree's side tolerance is 1e-7), so that cell gets kSliverValueTol.
constexpr double kValueTol = 1e-9;
constexpr double kSliverValueTol = 1e-7;

}  // namespace

TEST(TreeLp, ReachesTheMaximumOnTheStoppedCase) {
  const StoppedCase k;
  const Reference ref = exact_maximize(k.G, k.h, k.c);
  ASSERT_TRUE(ref.feasible);
  EXPECT_NEAR(dense_maximize(k.G, k.h, k.c), ref.value, kSliverValueTol);  // was 0.834, 0.011 off
}

TEST(TreeLp, ReachesTheMaximumOverTheStoppedCell) {
  // The stopped cell under random objectives, with its rows shuffled and its variables permuted
  // and mirrored (the box is unchanged): the ties fall to other rows and columns each time.
  const StoppedCase k;
  std::mt19937_64 rng(3);
  int unit = 0, failed = 0;
  for (int trial = 0; trial < 200; ++trial) {
    std::vector<int> rows(16), cols(8);
    std::iota(rows.begin(), rows.end(), 0);
    std::iota(cols.begin(), cols.end(), 0);
    if (trial % 2) {  // the other half as recorded
      std::shuffle(rows.begin(), rows.end(), rng);
      std::shuffle(cols.begin(), cols.end(), rng);
    }
    Eigen::MatrixXd G(16, 8);
    Eigen::VectorXd h(16);
    for (int j = 0; j < 8; ++j) {
      const double mirror = trial % 2 && rng() % 2 ? -1.0 : 1.0;
      for (int i = 0; i < 16; ++i) G(i, j) = mirror * k.G(rows[i], cols[j]);
    }
    for (int i = 0; i < 16; ++i) h(i) = k.h(rows[i]);
    const Eigen::VectorXd c = random_objective(rng, 8);
    const Reference ref = exact_maximize(G, h, c);
    ASSERT_TRUE(ref.feasible);
    const double got = dense_maximize(G, h, c);
    // A failure is allowed (the tree then asks the exact LP), a wrong optimum is not.
    if (std::isnan(got)) {
      ++failed;
      continue;
    }
    EXPECT_NEAR(got, ref.value, kSliverValueTol) << "trial " << trial;
    unit += c.cwiseAbs().sum() == 1.0;
  }
  EXPECT_GT(unit, 30);  // bounding-box LPs were among them
  // Before the fix 31 of the 200 failed and 12 stopped short of the maximum; now 2 fail (their
  // basis, solved from its rows, lies outside a row: the sliver is thinner than the rounding of
  // the dictionary's pivots) and none is wrong.
  EXPECT_LE(failed, 10);
}

namespace {

// A random polytope of rows of unit norm in [-1, 1]^n with a point p at least 0.02 inside
// every row (so its maximum is well posed) and degenerate in the ways the tree's cells are:
// rows through up to three shared vertices, repeated rows, the box's own faces repeated, thin
// slabs of nearly parallel rows (1e-6 to 1e-2 wide around p's margin) and tiny entries.
void degenerate_polytope(std::mt19937_64& rng, int n, Eigen::MatrixXd& G, Eigen::VectorXd& h) {
  std::normal_distribution<double> normal;
  std::uniform_real_distribution<double> uniform(-1, 1);
  const int m = n + static_cast<int>(rng() % (3 * n + 4));
  G.resize(m, n);
  h.resize(m);
  Eigen::VectorXd p(n);
  Eigen::MatrixXd V(n, 3);
  for (int j = 0; j < n; ++j) p(j) = 0.5 * uniform(rng);
  for (int v = 0; v < 3; ++v)
    for (int j = 0; j < n; ++j) V(j, v) = rng() % 4 == 0 ? (rng() % 2 ? 1.0 : -1.0) : uniform(rng);
  const bool tiny = rng() % 2;
  for (int i = 0; i < m; ++i) {
    const auto kind = rng() % 8;
    if (i > 0 && kind == 0) {  // a repeated row
      G.row(i) = G.row(i - 1);
      h(i) = h(i - 1);
      continue;
    }
    if (kind == 1) {  // a face of the box
      G.row(i).setZero();
      G(i, static_cast<int>(rng() % n)) = rng() % 2 ? 1.0 : -1.0;
      h(i) = 1;
      continue;
    }
    Eigen::VectorXd a(n);
    for (int j = 0; j < n; ++j) {
      a(j) = normal(rng);
      if (tiny && rng() % 3 == 0) a(j) *= std::pow(10.0, -2.0 - static_cast<double>(rng() % 6));
    }
    if (i > 0 && kind == 2) {  // with the previous row, a thin slab around p
      a = -G.row(i - 1).transpose() + 1e-2 * a;
      a.normalize();
      G.row(i) = a.transpose();
      h(i) = a.dot(p) + std::pow(10.0, -2.0 - static_cast<double>(rng() % 5));
      continue;
    }
    a.normalize();
    Eigen::VectorXd v = V.col(static_cast<int>(rng() % 3));
    if (a.dot(v - p) < 0) a = -a;
    if (kind >= 6 || a.dot(v - p) < 0.02) v = p + (0.02 + 0.5 * std::abs(normal(rng))) * a;
    G.row(i) = a.transpose();
    h(i) = a.dot(v);
  }
}

}  // namespace

TEST(TreeLp, MatchesCgalOnDegenerateProblems) {
  std::mt19937_64 rng(11);
  int unit = 0;
  for (int trial = 0; trial < 1500; ++trial) {
    const int n = 2 + static_cast<int>(rng() % 7);
    Eigen::MatrixXd G;
    Eigen::VectorXd h;
    degenerate_polytope(rng, n, G, h);
    const Eigen::VectorXd c = random_objective(rng, n);
    const Reference ref = exact_maximize(G, h, c);
    ASSERT_TRUE(ref.feasible) << "trial " << trial;
    const double got = dense_maximize(G, h, c);
    ASSERT_FALSE(std::isnan(got)) << "trial " << trial;
    EXPECT_NEAR(got, ref.value, kValueTol) << "trial " << trial << " n " << n;
    if (c.cwiseAbs().sum() == 1.0) {
      // A bounding-box LP: the tree takes its answer as an outer bound of the cell.
      EXPECT_GE(got, ref.value - kValueTol) << "trial " << trial;
      ++unit;
    }
  }
  EXPECT_GT(unit, 300);
}
