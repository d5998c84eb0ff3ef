// The overlap proof of the partition check (mpqp/overlap_proof.hpp) must never clear a partition
// whose regions overlap: planted overlaps (a duplicated region, a region shifted into its
// neighbour, a region inside another) are left to LPs and reported as the LP pass reports them.
// On valid partitions it clears every pair without an LP, and the check's figures are the LP
// pass's on every partition, including a solver output with overlapping pairs.
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "mpc3_fixture.hpp"
#include "mpqp/airpath_mpc.hpp"
#include "mpqp/benchmarks.hpp"
#include "mpqp/check.hpp"
#include "mpqp/lp.hpp"
#include "mpqp/overlap_proof.hpp"
#include "mpqp/partition_io.hpp"
#include "mpqp/solver.hpp"
#include "tests/support/run_command.hpp"

using namespace empc::mpqp;
using empc::mpqp::test::mpc3;
using empc::mpqp::test::region_at;

namespace {

CheckOptions options(OverlapMethod method, long samples = 2000, bool continuity = true) {
  CheckOptions o;
  o.samples = samples;
  o.threads = 2;
  o.overlap_method = method;
  o.continuity = continuity;
  return o;
}

// The report's figures, less the times and what only one method computes (how the LP pass split
// its candidates, and the proof's own figures).
nlohmann::json figures(const CheckReport& r) {
  nlohmann::json j = r.to_json();
  for (const char* key : {"seconds", "phase_seconds", "overlap_pairs_separated",
                          "overlap_pairs_tested", "overlap_method", "overlap_proof"})
    j.erase(key);
  return j;
}

// Checks `part` both ways; expects the same figures, and returns the proof's report.
CheckReport check_both(const Partition& part, const Problem& P, long samples = 2000,
                       bool continuity = true) {
  const CheckReport proof =
      check_partition(part, P, options(OverlapMethod::Adjacency, samples, continuity));
  const CheckReport lp = check_partition(part, P, options(OverlapMethod::Lp, samples, continuity));
  EXPECT_EQ(figures(proof).dump(), figures(lp).dump());
  EXPECT_EQ(proof.overlap_method, "adjacency");
  EXPECT_EQ(lp.overlap_method, "lp");
  return proof;
}

// The region at the middle of the box (inside the feasible set of these problems).
int middle_region(const Problem& P, const Partition& part) {
  return region_at(part, 0.5 * (P.theta_lb + P.theta_ub));
}

void expect_caught(const CheckReport& r) {
  EXPECT_FALSE(r.overlap_proof.at("complete").get<bool>()) << r.to_json().dump();
  EXPECT_GT(r.overlap_proof.at("unmatched_far_facets").get<long>(), 0);
  EXPECT_GE(r.overlaps, 1) << r.to_json().dump();
  EXPECT_FALSE(r.ok());
}

}  // namespace

TEST(OverlapProof, ClearsAValidPartitionWithoutLps) {
  const auto& [P, part] = mpc3();
  ASSERT_GT(part.regions.size(), 30u);
  const CheckReport r = check_both(part, P);
  EXPECT_TRUE(r.ok()) << r.to_json().dump();
  EXPECT_TRUE(r.overlap_proof.at("complete").get<bool>()) << r.to_json().dump();
  EXPECT_GE(r.overlap_proof.at("reference_region").get<int>(), 0);
  EXPECT_GT(r.overlap_proof.at("far_facets").get<long>(), static_cast<long>(part.regions.size()));
  EXPECT_EQ(r.overlap_pairs_tested, 0);
  EXPECT_GT(r.overlap_candidate_pairs, 0);
}

TEST(OverlapProof, CatchesADuplicatedRegion) {
  const auto& [P, part] = mpc3();
  const int r0 = middle_region(P, part);
  ASSERT_GE(r0, 0);
  Partition dup = part;
  dup.regions.push_back(part.regions[static_cast<std::size_t>(r0)]);
  expect_caught(check_both(dup, P));
}

TEST(OverlapProof, CatchesARegionShiftedIntoItsNeighbour) {
  const auto& [P, part] = mpc3();
  const int r0 = middle_region(P, part);
  ASSERT_GE(r0, 0);
  Partition shifted = part;
  Region& R = shifted.regions[static_cast<std::size_t>(r0)];
  Eigen::VectorXd delta = Eigen::VectorXd::Zero(P.p());
  delta(0) = 0.2 * R.radius;
  R.bth += R.Ath * delta;
  R.center += delta;
  expect_caught(check_both(shifted, P));
}

TEST(OverlapProof, CatchesARegionInsideAnother) {
  const auto& [P, part] = mpc3();
  const int r0 = middle_region(P, part);
  ASSERT_GE(r0, 0);
  const Region& R0 = part.regions[static_cast<std::size_t>(r0)];
  // A box around R0's centre, well inside R0, with R0's law.
  const Eigen::Index p = P.p();
  const double h = 0.3 * R0.radius;
  Region inner = R0;
  inner.Ath.resize(2 * p, p);
  inner.Ath << Eigen::MatrixXd::Identity(p, p), -Eigen::MatrixXd::Identity(p, p);
  inner.bth.resize(2 * p);
  inner.bth << (R0.center.array() + h).matrix(), (h - R0.center.array()).matrix();
  inner.radius = h;
  inner.active.push_back(P.m());  // a set of its own for the locator
  Partition nested = part;
  nested.regions.push_back(inner);
  expect_caught(check_both(nested, P));
}

// A region split in two across its centre: its neighbours now meet two regions across one facet
// (not facet to facet). The proof covers their far facets piece by piece and stays complete.
TEST(OverlapProof, CoversAFacetThatMeetsTwoRegions) {
  const auto& [P, part] = mpc3();
  const int r0 = middle_region(P, part);
  ASSERT_GE(r0, 0);
  const Region& R0 = part.regions[static_cast<std::size_t>(r0)];
  Partition split = part;
  Region lower = R0, upper = R0;
  const Eigen::Index p = P.p(), k = R0.Ath.rows();
  lower.Ath.conservativeResize(k + 1, p);
  lower.bth.conservativeResize(k + 1);
  lower.Ath.row(k) = Eigen::RowVectorXd::Unit(p, 0);
  lower.bth(k) = R0.center(0);
  upper.Ath.conservativeResize(k + 1, p);
  upper.bth.conservativeResize(k + 1);
  upper.Ath.row(k) = -Eigen::RowVectorXd::Unit(p, 0);
  upper.bth(k) = -R0.center(0);
  upper.active.push_back(P.m());  // a set of its own for the locator
  for (Region* h : {&lower, &upper}) {
    const Ball b = chebyshev_ball(h->Ath, h->bth, R0.center, 10.0);
    h->center = b.center;
    h->radius = b.radius;
  }
  split.regions[static_cast<std::size_t>(r0)] = lower;
  split.regions.push_back(upper);
  const CheckReport r = check_both(split, P);
  EXPECT_EQ(r.overlaps, 0) << r.to_json().dump();
  EXPECT_TRUE(r.overlap_proof.at("complete").get<bool>()) << r.to_json().dump();
}

// Without a point inside exactly one region (here every region is duplicated), nothing is
// proved: every pair goes to LPs.
TEST(OverlapProof, NeedsAReferencePoint) {
  const auto& [P, part] = mpc3();
  Partition twice = part;
  twice.regions.insert(twice.regions.end(), part.regions.begin(), part.regions.end());
  const ScaledRegions S = scale_regions(twice);
  const RegionBoxes boxes = region_boxes(twice, S, 2);
  std::vector<Eigen::VectorXd> centres;
  for (const Region& r : twice.regions) centres.push_back(S.to_s(r.center));
  const OverlapProof proof = prove_no_overlap(S, boxes, centres, 2);
  EXPECT_FALSE(proof.complete);
  EXPECT_EQ(proof.reference, -1);
  EXPECT_EQ(proof.unmatched_regions, static_cast<long>(twice.regions.size()));
}

// Random air-path problems (mpqp/airpath_mpc.hpp): the proof's figures are the LP pass's.
TEST(OverlapProof, SameFiguresAsTheLpPassOnRandomAirpathProblems) {
  for (const std::uint64_t seed : {1u, 7u, 9u}) {
    RandomAirpathOptions o;
    o.max_blocks = 2;
    o.max_horizon = 15;
    const Problem P = condense_airpath(random_airpath(seed, o));
    const Partition part = solve_mpqp(P);
    const CheckReport r = check_both(part, P, 500, false);
    EXPECT_EQ(r.overlaps, 0) << P.name;
    EXPECT_TRUE(r.overlap_proof.at("complete").get<bool>()) << P.name << r.to_json().dump();
  }
}

// A solver output the proof cannot clear (issue 19, generator seed 6: 166 far facets unmatched):
// the pairs it leaves go to LPs, and both methods give the same figures, no overlap. (The 4
// overlaps once reported here were the float Chebyshev LP's, which lost feasibility next to
// slivers of radius 1e-12: test_lp_chebyshev.cpp.) Disabled for CI's time budget (about 60 s:
// the solve and two checks of 1914 regions); run with --gtest_also_run_disabled_tests.
TEST(OverlapProof, DISABLED_SameFiguresAsTheLpPassWhereTheProofLeavesPairs) {
  const Problem P =
      load_problem(std::filesystem::path(EMPC_SOURCE_DIR) / "tests/mpqp/data/airpath_seed6.json");
  const Partition part = solve_mpqp(P);
  const CheckReport r = check_both(part, P, 500, false);
  EXPECT_EQ(r.overlaps, 0) << r.to_json().dump();
  EXPECT_FALSE(r.overlap_proof.at("complete").get<bool>());
}

// `empc mpqp check --overlap adjacency|lp`: the same figures both ways, the method and the proof's
// figures in the JSON, and a usage error for any other value.
TEST(OverlapProof, CliOption) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / "empc_overlap_proof_cli";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const auto& [P, part] = mpc3();
  save_problem(P, dir / "p.json");
  save_partition(part, dir / "part.json");
  const std::string base = std::string(EMPC_BINARY) + " mpqp check " +
                           (dir / "part.json").string() + " " + (dir / "p.json").string() +
                           " --samples 500 --quiet --json";
  nlohmann::json got[2];
  int k = 0;
  for (const char* m : {"adjacency", "lp"}) {
    const auto r = empc::test::run_command(base + " --overlap " + m);
    ASSERT_EQ(r.code, 0) << r.out;
    got[k] = nlohmann::json::parse(r.out);
    EXPECT_EQ(got[k]["overlap_method"], m);
    ++k;
  }
  EXPECT_TRUE(got[0]["overlap_proof"]["complete"].get<bool>());
  EXPECT_EQ(got[0]["overlap_pairs_tested"], 0);
  EXPECT_GT(got[1]["overlap_pairs_tested"].get<long>(), 0);
  EXPECT_EQ(got[0]["overlaps"], got[1]["overlaps"]);
  EXPECT_EQ(got[0]["overlap_candidate_pairs"], got[1]["overlap_candidate_pairs"]);
  EXPECT_NE(empc::test::run_command(base + " --overlap sometimes 2>/dev/null").code, 0);
  // The default is the proof.
  const auto d = empc::test::run_command(base);
  EXPECT_EQ(nlohmann::json::parse(d.out)["overlap_method"], "adjacency");
  fs::remove_all(dir);
}
