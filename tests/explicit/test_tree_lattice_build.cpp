// Lattice leaves built on a real partition (tree_lattice.hpp): the shipped design's FB mpQP at
// grid point (6, 10), solved here. The reference is the partition's own point-in-region law, not
// the tree: a lattice leaf must give it at uniform samples and at every region's Chebyshev centre
// within verify's 1e-8, with fewer splits than the plain law tree; lattice_max_laws = 0 must be
// the plain tree itself. The lattice's cache form round-trips and is validated, and blob version
// 3's writer refuses it.
#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <random>
#include <stdexcept>

#include "common/error.hpp"
#include "explicit/blob/blob_writer.hpp"
#include "explicit/controller_json.hpp"
#include "explicit/locate/tree.hpp"
#include "explicit/locate/tree_eval.hpp"
#include "explicit/synthetic/synthetic_partition.hpp"
#include "mpqp/problem.hpp"
#include "mpqp/solver.hpp"

namespace empc::expl {
namespace {

constexpr int kNu = 2;
constexpr double kVerifyTol = 1e-8;

const mpqp::Partition& partition() {
  static const mpqp::Partition part = [] {
    const mpqp::Problem q = mpqp::load_problem(std::filesystem::path(EMPC_SOURCE_DIR) /
                                               "tests/explicit/data/fb_6_10.json");
    mpqp::SolverOptions so;
    so.threads = 1;
    return mpqp::solve_mpqp(q, so);
  }();
  return part;
}

// Built once per lattice_max_laws for all the tests.
const TreeBuild& build(int lattice_max_laws) {
  static std::map<int, TreeBuild> built;
  auto it = built.find(lattice_max_laws);
  if (it != built.end()) return it->second;
  TreeOptions to;
  to.threads = 1;
  to.lattice_max_laws = lattice_max_laws;
  return built.emplace(lattice_max_laws, compile_explicit(partition(), kNu, {}, to)).first->second;
}

double error_at(const ExplicitController& c, const mpqp::Region& region,
                const Eigen::VectorXd& theta) {
  const Eigen::VectorXd u = region.K.topRows(kNu) * theta + region.k.head(kNu);
  return (evaluate(c, theta) - u).lpNorm<Eigen::Infinity>() /
         std::max(1.0, u.lpNorm<Eigen::Infinity>());
}

TEST(TreeLatticeBuild, LatticeLeavesGiveThePartitionsLawWithFewerSplits) {
  const mpqp::Partition& part = partition();
  const TreeBuild& plain = build(0);
  const TreeBuild& lattice = build(8);
  ASSERT_GT(lattice.stats.lattice_leaves, 0) << "the test needs cells of a few laws";
  EXPECT_LE(lattice.stats.lattice_most_laws, 8);
  EXPECT_LT(controller_storage(lattice.controller, 4).splits,
            controller_storage(plain.controller, 4).splits);
  std::string problem;
  EXPECT_EQ(tree_depth(lattice.controller, &problem), lattice.stats.depth) << problem;

  double worst = 0;
  int checked = 0, in_lattice = 0;
  const auto check = [&](std::size_t region, const Eigen::VectorXd& theta) {
    worst = std::max(worst, error_at(lattice.controller, part.regions[region], theta));
    ++checked;
    in_lattice += locate(lattice.controller, theta).lattice >= 0;
  };
  for (std::size_t i = 0; i < part.regions.size(); ++i) check(i, part.regions[i].center);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const int p = static_cast<int>(part.theta_lb.size());
  for (int s = 0; s < 20000; ++s) {
    Eigen::VectorXd theta(p);
    for (int j = 0; j < p; ++j)
      theta(j) = part.theta_lb(j) + unit(rng) * (part.theta_ub(j) - part.theta_lb(j));
    const int region = find_region(part, theta);
    if (region >= 0) check(static_cast<std::size_t>(region), theta);
  }
  EXPECT_GT(checked, 10000);
  EXPECT_GT(in_lattice, checked / 10) << "the lattice leaves must be where the points are";
  EXPECT_LE(worst, kVerifyTol);
}

TEST(TreeLatticeBuild, ZeroIsThePlainTree) {
  TreeOptions to;
  to.threads = 1;
  const TreeBuild plain = compile_explicit(partition(), kNu, {}, to);
  const TreeBuild& zero = build(0);
  ASSERT_EQ(zero.controller.nodes.size(), plain.controller.nodes.size());
  EXPECT_TRUE(zero.controller.lattices.empty());
  for (std::size_t i = 0; i < plain.controller.nodes.size(); ++i) {
    const TreeNode& a = plain.controller.nodes[i];
    const TreeNode& b = zero.controller.nodes[i];
    ASSERT_EQ(a.law, b.law) << "node " << i;
    ASSERT_EQ(a.left, b.left) << "node " << i;
    ASSERT_EQ(a.b, b.b) << "node " << i;
  }
  // On a plain tree the storage estimate is the blob writer's own size.
  EXPECT_EQ(
      controller_bytes(plain.controller, 4),
      controller_blob_size(plain.controller, plain.controller.p(), BlobScalar::Float32).bytes);
  EXPECT_EQ(
      controller_bytes(plain.controller, 8),
      controller_blob_size(plain.controller, plain.controller.p(), BlobScalar::Float64).bytes);
}

TEST(TreeLatticeBuild, CacheFormRoundTripsAndIsValidated) {
  const TreeBuild& lattice = build(8);
  const ExplicitController& c = lattice.controller;
  const ExplicitController back = controller_from_json(controller_to_json(c), "entry");
  ASSERT_EQ(back.lattices.size(), c.lattices.size());
  for (std::size_t i = 0; i < c.lattices.size(); ++i) {
    EXPECT_EQ(back.lattices[i].laws, c.lattices[i].laws);
    EXPECT_EQ(back.lattices[i].terms, c.lattices[i].terms);
  }
  for (std::size_t i = 0; i < c.nodes.size(); ++i)
    ASSERT_EQ(back.nodes[i].lattice, c.nodes[i].lattice);

  const auto message = [](const nlohmann::json& j) {
    try {
      controller_from_json(j, "entry");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  nlohmann::json j = controller_to_json(c);
  j["lattices"][0]["laws"][0] = static_cast<int>(c.laws.size());  // no such law
  EXPECT_NE(message(j).find("lattices[0].laws"), std::string::npos) << message(j);
  j = controller_to_json(c);
  j["lattices"][0]["terms"][0][0] = 1 << c.lattices[0].laws.size();  // a bit beyond its laws
  EXPECT_NE(message(j).find("lattices[0].terms"), std::string::npos) << message(j);
  j = controller_to_json(c);
  j.erase("lattices");  // the nodes name lattices that are not there
  EXPECT_NE(message(j).find("nodes[0]"), std::string::npos) << message(j);

  // Blob version 4 stores lattice leaves: the size estimate the tree reports is the writer's.
  EXPECT_EQ(controller_blob_size(c, c.p(), BlobScalar::Float32).bytes, controller_bytes(c, 4));
}

}  // namespace
}  // namespace empc::expl
