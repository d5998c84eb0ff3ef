// The second independent check of issue 19 (item 2), for degenerate problems too large to
// enumerate: at every region's Chebyshev centre, CGAL's exact QP gives the optimum; the region's
// law equals it, the region's active set is an optimal active set there (its rows tight, the
// gradient in the cone of its rows), and no other region holding the centre has an active set
// that is optimal there: the exact optimum names that region and no other.
#include <gtest/gtest.h>

#include <algorithm>
#include <string>

#include "mpqp/airpath_mpc.hpp"
#include "mpqp/benchmarks.hpp"
#include "mpqp/exact_qp.hpp"
#include "mpqp/solver.hpp"

using namespace empc::mpqp;

namespace {

// Whether S is an optimal active set at th for the exact optimum x: every row of S is tight
// (slack within 1e-9 of its norm) and -(H z + g) is a non-negative combination of S's rows
// (least squares, residual and negative part within 1e-7 relative). Where the tight rows are
// dependent the multipliers are not unique, so CGAL's own multipliers cannot name the set.
bool optimal_set(const Problem& P, const Eigen::VectorXd& th, const ExactQpResult& x,
                 const std::vector<int>& S) {
  const Eigen::VectorXd slack = P.b + P.B * th - P.A * x.z;
  Eigen::MatrixXd At(P.n(), static_cast<Eigen::Index>(S.size()));
  for (std::size_t a = 0; a < S.size(); ++a) {
    if (std::abs(slack(S[a])) > 1e-9 * P.A.row(S[a]).norm()) return false;
    At.col(static_cast<Eigen::Index>(a)) = P.A.row(S[a]).transpose();
  }
  const Eigen::VectorXd r = -(P.H * x.z + P.f + P.F * th);
  const double tol = 1e-7 * (1.0 + r.norm());
  if (S.empty()) return r.norm() <= tol;
  const Eigen::VectorXd lam = At.colPivHouseholderQr().solve(r);
  return (At * lam - r).norm() <= tol && lam.minCoeff() >= -tol;
}

void expect_centres_named(const Problem& P) {
  SolverStats st;
  const Partition part = solve_mpqp(P, {}, &st);
  ASSERT_TRUE(st.complete);
  EXPECT_GT(st.licq_failures, 0) << P.name;  // degenerate
  long wrong_law = 0, unnamed = 0, named_twice = 0;
  for (std::size_t r = 0; r < part.regions.size(); ++r) {
    const Region& R = part.regions[r];
    const ExactQpResult x = solve_qp_exact_at(P.H, P.f, P.F, P.A, P.b, P.B, R.center);
    ASSERT_EQ(x.status, QpStatus::Optimal) << P.name << " region " << r;
    const Eigen::VectorXd z = R.K * R.center + R.k;
    wrong_law += (z - x.z).cwiseAbs().maxCoeff() > 1e-8 * std::max(1.0, x.z.cwiseAbs().maxCoeff());
    unnamed += !optimal_set(P, R.center, x, R.active);
    for (std::size_t o = 0; o < part.regions.size(); ++o) {
      const Region& O = part.regions[o];
      if (o == r || (O.Ath * R.center - O.bth).maxCoeff() > 0.0) continue;
      named_twice += optimal_set(P, R.center, x, O.active);
    }
  }
  EXPECT_EQ(wrong_law, 0) << P.name;
  EXPECT_EQ(unnamed, 0) << P.name;
  EXPECT_EQ(named_twice, 0) << P.name;
}

}  // namespace

TEST(SolverExactCentres, NameTheirRegionOnRandomAirpath) {
  RandomAirpathOptions o;
  o.max_blocks = 2;
  for (std::uint64_t seed : {1, 3, 5})
    expect_centres_named(condense_airpath(random_airpath(seed, o)));
}

TEST(SolverExactCentres, NameTheirRegionOnTheTwoBlockTrackingMpc) {
  expect_centres_named(rate_tracking_mpc(2, 10));
}
