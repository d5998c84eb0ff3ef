// Rows that are linearly dependent right-hand side included (issue #3): wherever enough of them
// are tight, all are, LICQ fails for the tight set and every independent subset of it has a
// region with the same law. The solver must return one region per point (the lexicographic
// rule), cover the box and agree with the online QP; the primal QP must not cycle there.
#include <gtest/gtest.h>

#include "mpqp/benchmarks.hpp"
#include "mpqp/critical_region.hpp"
#include "mpqp/exact_qp.hpp"
#include "mpqp/lp.hpp"
#include "mpqp/polytope.hpp"
#include "mpqp/qp_primal.hpp"
#include "mpqp/redundancy_tolerance.hpp"
#include "solver_support.hpp"

using namespace empc::mpqp;
using empc::mpqp::test::expect_valid;
using empc::mpqp::test::solve_and_check;

namespace {

// z* = theta without constraints; rows 0 and 1 move with theta, rows 2 and 3 are the
// combinations row0 + row1 and 2 row0 + row1 of them (A, B and b alike), so all four are tight
// wherever rows 0 and 1 are.
Problem dependent_limits() {
  Problem P;
  P.H = Eigen::Matrix2d{{1.0, 0.3}, {0.3, 2.0}};
  P.f = Eigen::Vector2d::Zero();
  P.F = -P.H;
  Eigen::MatrixXd A(6, 2), B(6, 2);
  Eigen::VectorXd b(6);
  A.row(0) << 1, 0;
  B.row(0) << 0, 0.25;
  b(0) = 0.5;
  A.row(1) << 0, 1;
  B.row(1) << -0.25, 0;
  b(1) = 0.5;
  A.row(2) = A.row(0) + A.row(1);
  B.row(2) = B.row(0) + B.row(1);
  b(2) = b(0) + b(1);
  A.row(3) = 2 * A.row(0) + A.row(1);
  B.row(3) = 2 * B.row(0) + B.row(1);
  b(3) = 2 * b(0) + b(1);
  A.row(4) << -1, 0;
  B.row(4) << 0, 0;
  b(4) = 1.5;
  A.row(5) << 0, -1;
  B.row(5) << 0, 0;
  b(5) = 1.5;
  P.A = A;
  P.B = B;
  P.b = b;
  P.theta_lb = Eigen::Vector2d(-2, -2);
  P.theta_ub = Eigen::Vector2d(2, 2);
  P.name = "dependent limits";
  return P;
}

}  // namespace

TEST(DependentRows, HandMadeLimitsGiveOneRegionPerPoint) {
  const Problem P = dependent_limits();
  const auto s = solve_and_check(P, 20000);
  expect_valid(s, P.name);
  // The corner law z = (0.5 + 0.25 theta2, 0.5 - 0.25 theta1) holds at theta = (1.5, 1.5), in
  // exactly one region (the check's overlap LPs say the same for every pair).
  const Eigen::Vector2d th(1.5, 1.5);
  int holding = 0;
  for (const Region& r : s.part.regions) {
    if (((r.Ath * th - r.bth).array() > 1e-9).any()) continue;
    ++holding;
    const Eigen::VectorXd z = r.K * th + r.k;
    EXPECT_NEAR(z(0), 0.5 + 0.25 * 1.5, 1e-12);
    EXPECT_NEAR(z(1), 0.5 - 0.25 * 1.5, 1e-12);
  }
  EXPECT_EQ(holding, 1);
}

TEST(DependentRows, PrimalQpAtTheDependentCornerMatchesExact) {
  const Problem P = dependent_limits();
  const PrimalQp qp(P.H, P.A);
  for (double t1 : {0.5, 1.0, 2.0})
    for (double t2 : {0.5, 1.0, 2.0}) {
      const Eigen::Vector2d th(t1, t2);
      const Eigen::VectorXd g = P.f + P.F * th, b = P.b + P.B * th;
      const QpResult r = qp.solve(g, b);
      const ExactQpResult e = solve_qp_exact(P.H, g, P.A, b);
      ASSERT_EQ(e.status, QpStatus::Optimal);
      ASSERT_EQ(r.status, QpStatus::Optimal) << t1 << " " << t2;
      EXPECT_LE((r.z - e.z).cwiseAbs().maxCoeff(), 1e-10) << t1 << " " << t2;
    }
}

// The benchmark's 2-move-block tracking MPC (n = 5, m = 33, p = 8): the soft limits of one
// state at steps 5, 10, 25 and 50 are dependent once the moves have ended (rank 3 of 5 rows).
// Before the lexicographic rule its partition had ~1.2e5 overlapping pairs, and the primal QP
// cycled at 234 centres. About 10 s in Release (2 threads); exclude with
// --gtest_filter=-DependentRows.TwoBlockTrackingMpcPassesEveryCheck where that is too slow.
TEST(DependentRows, TwoBlockTrackingMpcPassesEveryCheck) {
  const Problem P = rate_tracking_mpc(2);
  const auto s = solve_and_check(P, 5000);
  expect_valid(s, P.name);
  EXPECT_EQ(s.report.facets_without_neighbour, 0);
}

// Chebyshev centres of the 2-block tracking MPC where the primal QP used to cycle between
// working sets to its iteration limit (it added a tight row dependent on its working set); the
// check counted them as infeasible. They must solve, and match CGAL's exact QP.
TEST(DependentRows, PrimalQpDoesNotCycleAtDegenerateTrackingPoints) {
  const Problem P = rate_tracking_mpc(2);
  const PrimalQp qp(P.H, P.A);
  const std::vector<std::vector<double>> points{
      {-0.049999445338472955, -0.009999445338472948, 0.49999944533847296, -0.09999944533847296,
       1.0000005546615274, 0.23500000000001228, 95.43998128683788, 50.0},
      {0.017577919882281277, -0.006671278657845256, 0.49667127865784516, 0.08570925279232418,
       1.0033287213421547, 0.0702119484591297, 49.99999999999941, 99.99667127865786},
      {0.04892331596138273, 0.008923315961382735, -0.4989233159613827, 0.021487439861887624,
       2.7989233159613827, 0.021076684038617302, 3.4830796147019742, 98.03597874519868},
      {0.049999545408854734, 0.009999545408854728, -0.4999995454088547, 0.09999954540885472,
       2.799999545408854, 0.2349999999999903, 3.5732595966715746, 50.0}};
  for (const auto& pt : points) {
    const Eigen::VectorXd th = Eigen::Map<const Eigen::VectorXd>(pt.data(), 8);
    const Eigen::VectorXd g = P.f + P.F * th, b = P.b + P.B * th;
    const QpResult r = qp.solve(g, b);
    const ExactQpResult e = solve_qp_exact(P.H, g, P.A, b);
    ASSERT_EQ(e.status, QpStatus::Optimal);
    ASSERT_EQ(r.status, QpStatus::Optimal) << th.transpose();
    EXPECT_LE((r.z - e.z).cwiseAbs().maxCoeff() / std::max(1.0, e.z.cwiseAbs().maxCoeff()), 1e-8);
  }
}

// Active sets of the 3-block tracking MPC (n = 7, m = 37, no duplicate rows) where the partition
// failed the check. Each region is built alone and its law compared with CGAL's exact QP at
// the point of each facet farthest out (the facet points of the continuity check lie on them).
// - {8 10 14 24 28 32 34}: seven active rows, row 22 exactly dependent on them right-hand side
//   included; A_22 K - B_22 came out 1.3e-10 (rounding, |K| = 447), past the absolute 1e-10 of
//   the identically-tight test, and was kept as a region row of arbitrary direction.
// - the others: slivers of nearly dependent rows with |K| 1e6..3e7, whose laws solved once in
//   double were off by 1e-7 to 2e-6 at their facets (jumps of the check), before refinement.
TEST(DependentRows, ThreeBlockSliverLawsAreExactAtTheirFacets) {
  const ScaledProblem S = scale_to_unit_box(rate_tracking_mpc(3));
  const Problem& P = S.P;
  const RegionBuilder builder(P);
  const std::vector<std::vector<int>> sets{{8, 10, 14, 24, 28, 32, 34},
                                           {12, 20, 22, 28, 32, 35},
                                           {15, 20, 23, 29, 33, 34},
                                           {13, 14, 21, 22, 32, 35},
                                           {1, 13, 21, 22, 30, 32, 34}};
  for (const auto& set : sets) {
    RegionRows rr;
    ASSERT_TRUE(builder.build(set, rr));
    if (set[0] == 8) {
      for (int t : rr.tags) EXPECT_NE(t, 22) << "an identically tight row kept as a region row";
    }
    const Ball ball = chebyshev_ball(rr.A, rr.b, Eigen::VectorXd::Zero(P.p()), 10.0);
    ASSERT_GT(ball.radius, 0.0);
    int tested = 0;
    for (Eigen::Index f = 0; f < rr.A.rows(); ++f) {
      const LpResult lp = solve_lp(-rr.A.row(f).transpose(), rr.A, rr.b, ball.center);
      if (lp.status != LpStatus::Optimal) continue;  // as in the check: degenerate slivers
      ++tested;
      const Eigen::VectorXd s = lp.x;
      const ExactQpResult e = solve_qp_exact(P.H, P.f + P.F * s, P.A, P.b + P.B * s);
      ASSERT_EQ(e.status, QpStatus::Optimal);
      const Eigen::VectorXd z = rr.K * s + rr.k;
      EXPECT_LE((z - e.z).cwiseAbs().maxCoeff() / std::max(1.0, e.z.cwiseAbs().maxCoeff()), 1e-8)
          << "set starting " << set[0] << " facet " << f;
    }
    EXPECT_GE(tested, P.p()) << "set starting " << set[0];
  }
}

// Two more 3-block slivers (radius ~5e-9, |K| ~ 3e6..5e6 in the unit box): among their rows is a
// multiplier row violated by less than 1e-9 all over the true region, so irredundant_rows with a
// fixed 1e-9 dropped it, and the region reached past its boundary, where its steep law is wrong
// (by 7e-3 and 1.2e-4 at the region's farthest vertices, with the lost row). With the tolerance
// scaled by |K| the region keeps that row and its law is the exact optimizer at every vertex
// reached by maximising a facet's normal.
TEST(DependentRows, ThreeBlockSliverRegionsKeepBarelyViolatedRows) {
  const ScaledProblem S = scale_to_unit_box(rate_tracking_mpc(3));
  const Problem& P = S.P;
  const RegionBuilder builder(P);
  for (const std::vector<int>& set : {std::vector<int>{1, 13, 16, 21, 22, 32, 34},
                                      std::vector<int>{11, 12, 17, 20, 23, 33, 35}}) {
    RegionRows rr;
    ASSERT_TRUE(builder.build(set, rr));
    const Ball ball = chebyshev_ball(rr.A, rr.b, Eigen::VectorXd::Zero(P.p()), 10.0);
    ASSERT_GT(ball.radius, 0.0);
    std::vector<char> is_box(rr.tags.size());
    for (std::size_t i = 0; i < rr.tags.size(); ++i) is_box[i] = builder.is_box_tag(rr.tags[i]);
    const Irredundant irr =
        irredundant_rows(rr.A, rr.b, is_box, ball.center, 1, redundancy_tolerance(rr.K));
    Eigen::MatrixXd A(static_cast<Eigen::Index>(irr.rows.size()), P.p());
    Eigen::VectorXd b(A.rows());
    for (Eigen::Index r = 0; r < A.rows(); ++r) {
      A.row(r) = rr.A.row(irr.rows[static_cast<std::size_t>(r)]);
      b(r) = rr.b(irr.rows[static_cast<std::size_t>(r)]);
    }
    int tested = 0;
    for (Eigen::Index f = 0; f < A.rows(); ++f) {
      const LpResult lp = solve_lp(-A.row(f).transpose(), A, b, ball.center);
      if (lp.status != LpStatus::Optimal) continue;
      ++tested;
      const ExactQpResult e = solve_qp_exact(P.H, P.f + P.F * lp.x, P.A, P.b + P.B * lp.x);
      ASSERT_EQ(e.status, QpStatus::Optimal);
      const Eigen::VectorXd z = rr.K * lp.x + rr.k;
      EXPECT_LE((z - e.z).cwiseAbs().maxCoeff() / std::max(1.0, e.z.cwiseAbs().maxCoeff()), 1e-8)
          << "set starting " << set[0] << " facet " << f;
    }
    EXPECT_GE(tested, P.p()) << "set starting " << set[0];
  }
}
