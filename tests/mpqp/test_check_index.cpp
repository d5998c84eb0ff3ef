// The partition check's spatial index and overlap prefilter must not change a decision: the
// R-tree answers as a linear scan over the boxes, the indexed region search as a scan over all
// regions, and planted faults (a hole, a shifted copy of a region, a region across two others) are
// reported as before, with the same figures as without the index and the prefilter.
#include <gtest/gtest.h>

#include <random>

#include "mpc3_fixture.hpp"
#include "mpqp/benchmarks.hpp"
#include "mpqp/box_index.hpp"
#include "mpqp/check.hpp"
#include "mpqp/region_locator.hpp"
#include "mpqp/solver.hpp"

using namespace empc::mpqp;
using empc::mpqp::test::mpc3;
using empc::mpqp::test::region_at;

namespace {

std::vector<int> brute_query(const std::vector<Eigen::VectorXd>& lo,
                             const std::vector<Eigen::VectorXd>& hi, const Eigen::VectorXd& qlo,
                             const Eigen::VectorXd& qhi) {
  std::vector<int> out;
  for (std::size_t r = 0; r < lo.size(); ++r)
    if ((lo[r].array() <= qhi.array()).all() && (qlo.array() <= hi[r].array()).all())
      out.push_back(static_cast<int>(r));
  return out;
}

// Every report figure but the times, the discontinuity details (the first 20 found by threads)
// and, when `b` ran without the prefilter, the split of the candidate pairs into separated and LP
// ones.
void expect_same(const CheckReport& a, const CheckReport& b) {
  nlohmann::json ja = a.to_json(), jb = b.to_json();
  for (auto* j : {&ja, &jb})
    for (const char* key :
         {"seconds", "phase_seconds", "overlap_pairs_separated", "overlap_pairs_tested"})
      j->erase(key);
  EXPECT_EQ(ja.dump(), jb.dump());
}

CheckOptions options(bool index, bool prefilter = true) {
  CheckOptions o;
  o.samples = 4000;
  o.threads = 2;
  o.index = index;
  o.overlap_prefilter = prefilter;
  o.overlap_method = OverlapMethod::Lp;  // the LP pass's prefilter is under test
  return o;
}

Region box_region(const Eigen::VectorXd& lo, const Eigen::VectorXd& hi, const Region& law) {
  const Eigen::Index p = lo.size();
  Region r = law;
  r.Ath.resize(2 * p, p);
  r.Ath << Eigen::MatrixXd::Identity(p, p), -Eigen::MatrixXd::Identity(p, p);
  r.bth.resize(2 * p);
  r.bth << hi, -lo;
  r.center = 0.5 * (lo + hi);
  r.radius = 0.5 * (hi - lo).minCoeff();
  return r;
}

}  // namespace

TEST(BoxIndex, AnswersAsALinearScan) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> U(-1.0, 1.0), W(0.0, 0.4);
  for (int p : {1, 2, 3, 5, 8, 11}) {
    std::vector<Eigen::VectorXd> lo, hi;
    for (int r = 0; r < 400; ++r) {
      Eigen::VectorXd a(p), w(p);
      for (int q = 0; q < p; ++q) {
        a(q) = U(rng);
        w(q) = r % 7 == 0 ? 0.0 : W(rng);  // some flat boxes
      }
      lo.push_back(a);
      hi.push_back(a + w);
    }
    const BoxIndex index(lo, hi);
    EXPECT_EQ(index.indexed(), p <= 8);
    std::vector<int> got;
    for (int k = 0; k < 300; ++k) {
      Eigen::VectorXd qlo(p), w(p);
      for (int q = 0; q < p; ++q) {
        qlo(q) = U(rng);
        w(q) = k % 3 == 0 ? 0.0 : 0.3 * W(rng);  // points and boxes
      }
      if (k % 10 == 0) qlo = hi[static_cast<std::size_t>(k) % hi.size()];  // touching a corner
      const Eigen::VectorXd qhi = qlo + w;
      index.query(qlo, qhi, got);
      EXPECT_EQ(got, brute_query(lo, hi, qlo, qhi)) << "p=" << p << " query " << k;
    }
  }
}

TEST(RegionLocator, IndexedSearchFindsTheRegionAFullScanFinds) {
  const auto& [P, part] = mpc3();
  ASSERT_EQ(P.p(), 3);
  ASSERT_GT(part.regions.size(), 30u);
  const ScaledRegions S = scale_regions(part);
  const RegionBoxes boxes = region_boxes(part, S, 2);
  const Locator indexed(part, S, &boxes, true), scan(part, S, &boxes, false);
  // The first region holding s within tol, in index order: the answer of the former full scan.
  auto first = [&](const Eigen::VectorXd& s, double tol) {
    for (int r = 0; r < scan.regions(); ++r)
      if (scan.contains(r, s, tol)) return r;
    return -1;
  };
  std::vector<Eigen::VectorXd> points;
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> U(-1.2, 1.2);  // also outside the box
  for (int k = 0; k < 3000; ++k) points.push_back(Eigen::Vector3d(U(rng), U(rng), U(rng)));
  // Points straddling each facet at the containment tolerance, where a box too tight would lose
  // the region.
  for (std::size_t r = 0; r < part.regions.size(); ++r) {
    const Eigen::VectorXd x0 = S.to_s(part.regions[r].center);
    for (Eigen::Index f = 0; f < S.A[r].rows(); ++f)
      for (double d : {-2e-9, 0.0, 0.5e-9, 0.99e-9, 1.5e-9}) {
        const Eigen::VectorXd a = S.A[r].row(f).transpose();
        points.push_back(x0 - (a.dot(x0) - S.b[r](f) - d) * a);
      }
  }
  long found = 0;
  for (const Eigen::VectorXd& s : points) {
    bool by_scan = false;
    const int expect = first(s, Locator::kTol);
    EXPECT_EQ(indexed.locate(s, nullptr, by_scan), expect);
    EXPECT_EQ(scan.locate(s, nullptr, by_scan), expect);
    found += expect >= 0;
    // A filtered search with a tighter tolerance, as the continuity check makes.
    const auto odd = [](int c) { return c % 2 == 1; };
    EXPECT_EQ(indexed.locate_if(s, nullptr, by_scan, 1e-10, odd),
              scan.locate_if(s, nullptr, by_scan, 1e-10, odd));
  }
  EXPECT_GT(found, 1000);
}

TEST(CheckIndex, SameReportOnAValidPartition) {
  const auto& [P, part] = mpc3();
  const CheckReport a = check_partition(part, P, options(true));
  const CheckReport b = check_partition(part, P, options(false, false));
  EXPECT_TRUE(a.ok()) << a.to_json().dump();
  expect_same(a, b);
  EXPECT_GT(a.overlap_candidate_pairs, 0);
  EXPECT_EQ(a.overlap_candidate_pairs, a.overlap_pairs_separated + a.overlap_pairs_tested);
  // Neighbours' boxes meet, but a facet row separates nearly all of them.
  EXPECT_GT(a.overlap_pairs_separated, 0);
  EXPECT_EQ(b.overlap_pairs_separated, 0);
}

TEST(CheckIndex, PlantedHoleIsStillReported) {
  const auto& [P, part] = mpc3();
  Partition holed = part;
  const int r0 = region_at(part, 0.5 * (P.theta_lb + P.theta_ub));
  ASSERT_GE(r0, 0);
  holed.regions.erase(holed.regions.begin() + r0);
  const CheckReport a = check_partition(holed, P, options(true));
  const CheckReport b = check_partition(holed, P, options(false));
  EXPECT_FALSE(a.ok());
  EXPECT_GT(a.uncovered, 0);
  EXPECT_GE(a.facets_without_neighbour, 2);
  EXPECT_EQ(a.overlaps, 0);
  expect_same(a, b);
}

TEST(CheckIndex, PlantedOverlapsAreStillReported) {
  const auto& [P, part] = mpc3();
  const Eigen::VectorXd mid = 0.5 * (P.theta_lb + P.theta_ub);
  const int r0 = region_at(part, mid);
  ASSERT_GE(r0, 0);
  const Region& R0 = part.regions[static_cast<std::size_t>(r0)];

  // A copy of a region shifted by a tenth of its Chebyshev radius.
  Partition shifted = part;
  Region copy = R0;
  Eigen::VectorXd delta = Eigen::VectorXd::Zero(P.p());
  delta(0) = 0.1 * R0.radius;
  copy.bth += copy.Ath * delta;
  copy.center += delta;
  shifted.regions.push_back(copy);
  const CheckReport a = check_partition(shifted, P, options(true));
  EXPECT_FALSE(a.ok());
  EXPECT_GE(a.overlaps, 1);
  expect_same(a, check_partition(shifted, P, options(false, false)));

  // A small box around a point where R0 meets a neighbour: it overlaps both.
  // Walk from R0's centre towards another region's centre (inside the convex feasible set) to the
  // first point out of R0, then bisect to the boundary.
  const Eigen::VectorXd far = part.regions[r0 == 0 ? 1 : 0].center;
  Eigen::VectorXd in = R0.center, out = R0.center;
  for (int k = 1; k <= 1000 && region_at(part, out) == r0; ++k)
    out = R0.center + (k / 1000.0) * (far - R0.center);
  const int r1 = region_at(part, out);
  ASSERT_GE(r1, 0);
  ASSERT_NE(r1, r0);
  for (int k = 0; k < 60; ++k) {
    const Eigen::VectorXd m = 0.5 * (in + out);
    (region_at(part, m) == r0 ? in : out) = m;
  }
  const double h = 0.3 * std::min(R0.radius, part.regions[static_cast<std::size_t>(r1)].radius);
  Partition across = part;
  across.regions.push_back(box_region(in.array() - h, in.array() + h, R0));
  const CheckReport c = check_partition(across, P, options(true));
  EXPECT_FALSE(c.ok());
  EXPECT_GE(c.overlaps, 2) << c.to_json().dump();
  expect_same(c, check_partition(across, P, options(false, false)));
}
