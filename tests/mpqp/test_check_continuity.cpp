// The continuity check of check_partition on a law with a steep sliver: z = clamp(K theta_1, 0, 1)
// with K = 1e7 over theta in [-1, 1]^2. Its partition is {z = 0}, a sliver {z = K theta_1} of
// width 1e-7 and {z = 1}. The former check stepped 1e-6 across each facet, landed beyond the
// sliver and compared z = 0 with z = 1 at the facet: a false failure. The check must pass the
// correct partition, and must still catch a partition without the sliver (a facet with no
// neighbour) and one whose laws really jump.
#include <gtest/gtest.h>

#include "mpqp/check.hpp"
#include "mpqp/solver.hpp"

using namespace empc::mpqp;

namespace {

constexpr double kSlope = 1e7;

Problem steep_clamp() {
  Problem P;
  P.H = Eigen::MatrixXd::Identity(1, 1);
  P.f = Eigen::VectorXd::Zero(1);
  P.F = Eigen::MatrixXd::Zero(1, 2);
  P.F(0, 0) = -kSlope;  // unconstrained optimum z = K theta_1
  P.A.resize(2, 1);
  P.A << 1, -1;  // z <= 1, -z <= 0
  P.b = Eigen::Vector2d(1, 0);
  P.B = Eigen::MatrixXd::Zero(2, 2);
  P.theta_lb = -Eigen::Vector2d::Ones();
  P.theta_ub = Eigen::Vector2d::Ones();
  P.name = "steep clamp";
  return P;
}

// A region a theta_1 <= c within the box, with the law z = g theta_1 + h.
Region slab(double lo, double hi, double g, double h, std::vector<int> active) {
  Region r;
  r.Ath.resize(6, 2);
  r.bth.resize(6);
  r.Ath << 1, 0, -1, 0, 0, 1, 0, -1, 1, 0, -1, 0;
  r.bth << 1, 1, 1, 1, hi, -lo;
  r.K = Eigen::MatrixXd::Zero(1, 2);
  r.K(0, 0) = g;
  r.k = Eigen::VectorXd::Constant(1, h);
  r.Vq = Eigen::MatrixXd::Zero(2, 2);
  r.vl = Eigen::VectorXd::Zero(2);
  r.active = std::move(active);
  r.center = Eigen::Vector2d(0.5 * (lo + hi), 0.0);
  r.radius = 0.5 * (hi - lo);
  return r;
}

Partition partition_of(std::vector<Region> regions) {
  Partition part;
  part.name = "steep clamp";
  part.theta_lb = -Eigen::Vector2d::Ones();
  part.theta_ub = Eigen::Vector2d::Ones();
  part.regions = std::move(regions);
  return part;
}

// The correct partition with the sliver ending `gap` short of the region beyond.
Partition sliver_short_by(double gap) {
  return partition_of({slab(-1, 0, 0, 0, {1}), slab(0, 1 / kSlope - gap, kSlope, 0, {}),
                       slab(1 / kSlope, 1, 0, 1, {0})});
}

CheckOptions options() {
  CheckOptions o;
  o.samples = 2000;
  return o;
}

}  // namespace

TEST(CheckContinuity, SliverBetweenTwoRegionsIsNotAFalseFailure) {
  const Problem P = steep_clamp();
  const Partition part = partition_of(
      {slab(-1, 0, 0, 0, {1}), slab(0, 1 / kSlope, kSlope, 0, {}), slab(1 / kSlope, 1, 0, 1, {0})});
  const CheckReport rep = check_partition(part, P, options());
  EXPECT_TRUE(rep.ok()) << rep.to_json().dump();
  EXPECT_EQ(rep.discontinuities, 0);
  EXPECT_EQ(rep.facets_without_neighbour, 0);
  // Both facets of the sliver and the facet of each outer region were compared.
  EXPECT_EQ(rep.facets_tested, 4);
  EXPECT_LE(rep.max_jump, 1e-9);
}

TEST(CheckContinuity, TheSolverFindsTheSliver) {
  const Problem P = steep_clamp();
  SolverStats st;
  const Partition part = solve_mpqp(P, {}, &st);
  EXPECT_EQ(part.regions.size(), 3u);
  const CheckReport rep = check_partition(part, P, options());
  EXPECT_TRUE(rep.ok()) << rep.to_json().dump();
  EXPECT_EQ(rep.facets_tested, 4);
}

TEST(CheckContinuity, MissingSliverIsCaught) {
  const Problem P = steep_clamp();
  const Partition part = partition_of({slab(-1, 0, 0, 0, {1}), slab(1 / kSlope, 1, 0, 1, {0})});
  const CheckReport rep = check_partition(part, P, options());
  EXPECT_FALSE(rep.ok());
  EXPECT_EQ(rep.facets_without_neighbour, 2) << rep.to_json().dump();
}

TEST(CheckContinuity, GenuineJumpIsCaught) {
  // The law jumps from 0 to 1 at theta_1 = 0 (the regions meet facet to facet): a discontinuity,
  // whatever the samples say.
  const Problem P = steep_clamp();
  const Partition part = partition_of({slab(-1, 0, 0, 0, {1}), slab(0, 1, 0, 1, {0})});
  CheckOptions o = options();
  const CheckReport rep = check_partition(part, P, o);
  EXPECT_FALSE(rep.ok());
  EXPECT_EQ(rep.discontinuities, 2) << rep.to_json().dump();
  EXPECT_NEAR(rep.max_jump, 1.0, 1e-12);
  EXPECT_EQ(rep.facets_without_neighbour, 0);
}

TEST(CheckContinuity, RoundingMisfitAtASteepFacetIsNotAJump) {
  // The sliver ends 2e-13 short of the region beyond (its facet's rounding, as a steep law's
  // multiplier row has it): at the sliver's facet point the steep law has not reached 1 yet and
  // differs from the flat law beyond by K * 2e-13 = 2e-6, although both laws are exact on their
  // own side. The misfit explains that difference: no discontinuity.
  const double gap = 2e-13;
  const CheckReport rep = check_partition(sliver_short_by(gap), steep_clamp(), options());
  EXPECT_TRUE(rep.ok()) << rep.to_json().dump();
  EXPECT_EQ(rep.facets_tested, 4);
  EXPECT_NEAR(rep.max_jump, kSlope * gap, 1e-7);
  EXPECT_LE(rep.max_unexplained_jump, 1e-8);
}

TEST(CheckContinuity, MisfitBeyondRoundingIsStillAJump) {
  // The same with a gap of 5e-10: within the searches' containment tolerance (1e-9), so the
  // region beyond is still the neighbour, but past what rounding explains (1e-10): the jump of
  // K * 5e-10 = 5e-3 is reported.
  const double gap = 5e-10;
  const CheckReport rep = check_partition(sliver_short_by(gap), steep_clamp(), options());
  EXPECT_FALSE(rep.ok());
  EXPECT_EQ(rep.discontinuities, 1) << rep.to_json().dump();
  EXPECT_NEAR(rep.max_jump, kSlope * gap, 1e-6);
  EXPECT_GT(rep.max_unexplained_jump, 1e-3);
}
